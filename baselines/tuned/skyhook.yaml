# Tuned gains of the skyhook controller, per actuator mode, and the search behind them.
# Written by `python -m baselines.tune`: rerun it rather than editing by hand.
controller: skyhook
tuned_on:
  suite: standard
  suite_version: 1
  suite_sha256: 4ad95f762acfcdd225999db3d8873dc7b98a460995c0bcc70cd7962734f53495
  split: public
  scored_on: held_out
objective: 'leaderboard score: IQM over episodes of mean(f1, f2, f3 ratio to passive on the same road)'
design: untuned gains, law off (= passive; velocity feedback only), scrambled Sobol points (scipy.stats.qmc.Sobol, seed 20240607,
  3 significant digits)
modes:
  active:
    gains:
      c_sky: 35800.0
    held_out:
      tuned:
        score: 0.6977218213088667
        chatter: 0.24561789296730907
        limit_hits: 0.0
      untuned:
        score: 0.7136325339428223
        chatter: 0.19566396346030032
        limit_hits: 0.0
    public:
      tuned:
        score: 0.6935530832370502
        chatter: 0.24498709126426094
        limit_hits: 1.3666666666666667
      untuned:
        score: 0.7113767710046182
        chatter: 0.19546563395579455
        limit_hits: 1.0333333333333334
    search:
      space:
        c_sky:
          low: 1000.0
          high: 100000.0
          scale: log
      fixed: {}
      sobol_points: 16
      chatter_limit: null
      passive_limit_hits: 14.5
      limit_hits_cap: 14.5
      candidates:
      - c_sky: 20000.0
        score: 0.71138
        chatter: 0.19547
        limit_hits: 1.03333
      - c_sky: 0.0
        score: 1.0
        chatter: 0.0
        limit_hits: 14.5
      - c_sky: 1710.0
        score: 0.92008
        chatter: 0.12442
        limit_hits: 6.46667
      - c_sky: 94200.0
        score: 0.71323
        chatter: 0.36841
        limit_hits: 1.53333
      - c_sky: 21000.0
        score: 0.70884
        chatter: 0.1989
        limit_hits: 1.1
      - c_sky: 3670.0
        score: 0.85965
        chatter: 0.13286
        limit_hits: 3.46667
      - c_sky: 7840.0
        score: 0.78787
        chatter: 0.15004
        limit_hits: 1.66667
      - c_sky: 14100.0
        score: 0.73504
        chatter: 0.17437
        limit_hits: 0.66667
      - c_sky: 35800.0
        score: 0.69355
        chatter: 0.24499
        limit_hits: 1.36667
      - c_sky: 2040.0
        score: 0.90807
        chatter: 0.12587
        limit_hits: 5.96667
      - c_sky: 2700.0
        score: 0.88648
        chatter: 0.12873
        limit_hits: 4.83333
      - c_sky: 47300.0
        score: 0.69434
        chatter: 0.27557
        limit_hits: 1.46667
      - c_sky: 10700.0
        score: 0.75929
        chatter: 0.16137
        limit_hits: 1.06667
      - c_sky: 5910.0
        score: 0.81423
        chatter: 0.14222
        limit_hits: 2.26667
      - c_sky: 4910.0
        score: 0.83207
        chatter: 0.13807
        limit_hits: 2.5
      - c_sky: 28400.0
        score: 0.6973
        chatter: 0.22299
        limit_hits: 1.23333
      - c_sky: 69900.0
        score: 0.70261
        chatter: 0.32537
        limit_hits: 1.5
      - c_sky: 1270.0
        score: 0.93755
        chatter: 0.12248
        limit_hits: 7.13333
  semi_active:
    gains:
      c_sky: 40900.0
      base_damping: 0.0739
    held_out:
      tuned:
        score: 0.816024166591729
        chatter: 0.6708214277106719
        limit_hits: 12.9
      untuned:
        score: 0.8219052407275302
        chatter: 0.6759053452717414
        limit_hits: 14.3
    public:
      tuned:
        score: 0.8088471600602657
        chatter: 0.6703805531849336
        limit_hits: 17.766666666666666
      untuned:
        score: 0.8170637148196884
        chatter: 0.6775262892290653
        limit_hits: 20.666666666666668
    search:
      space:
        c_sky:
          low: 1000.0
          high: 100000.0
          scale: log
        base_damping:
          low: 0.0
          high: 1.0
          scale: linear
      fixed: {}
      sobol_points: 16
      chatter_limit: null
      passive_limit_hits: 14.5
      limit_hits_cap: 20.666666666666668
      candidates:
      - c_sky: 20000.0
        base_damping: 0.0
        score: 0.81706
        chatter: 0.67753
        limit_hits: 20.66667
      - c_sky: 0.0
        base_damping: 1.0
        score: 1.0
        chatter: 0.61151
        limit_hits: 14.5
      - c_sky: 1710.0
        base_damping: 0.5
        score: 0.94882
        chatter: 0.67353
        limit_hits: 54.43333
      - c_sky: 55400.0
        base_damping: 0.557
        score: 0.82146
        chatter: 0.65984
        limit_hits: 16.9
      - c_sky: 25900.0
        base_damping: 0.216
        score: 0.81021
        chatter: 0.66295
        limit_hits: 17.53333
      - c_sky: 8360.0
        base_damping: 0.774
        score: 0.88133
        chatter: 0.63117
        limit_hits: 10.6
      - c_sky: 3310.0
        base_damping: 0.0479
        score: 1.07864
        chatter: 0.78626
        limit_hits: 176.4
      - c_sky: 10100.0
        base_damping: 0.989
        score: 0.90328
        chatter: 0.6266
        limit_hits: 9.96667
      - c_sky: 69300.0
        base_damping: 0.27
        score: 0.81437
        chatter: 0.6704
        limit_hits: 17.53333
      - c_sky: 2100.0
        base_damping: 0.71
        score: 0.92342
        chatter: 0.63652
        limit_hits: 16.13333
      - c_sky: 2740.0
        base_damping: 0.164
        score: 1.01902
        chatter: 0.75604
        limit_hits: 139.6
      - c_sky: 91100.0
        base_damping: 0.846
        score: 0.82476
        chatter: 0.66434
        limit_hits: 16.2
      - c_sky: 13600.0
        base_damping: 0.38
        score: 0.82082
        chatter: 0.6553
        limit_hits: 15.23333
      - c_sky: 4530.0
        base_damping: 0.563
        score: 0.87213
        chatter: 0.64992
        limit_hits: 16.23333
      - c_sky: 6430.0
        base_damping: 0.353
        score: 0.84168
        chatter: 0.67412
        limit_hits: 19.1
      - c_sky: 19700.0
        base_damping: 0.668
        score: 0.84369
        chatter: 0.64336
        limit_hits: 12.9
      - c_sky: 40900.0
        base_damping: 0.0739
        score: 0.80885
        chatter: 0.67038
        limit_hits: 17.76667
      - c_sky: 1260.0
        base_damping: 0.89
        score: 0.95609
        chatter: 0.61557
        limit_hits: 11.63333
  semi_active_onoff:
    gains:
      c_sky: 20000.0
      base_damping: 0.0
    held_out:
      tuned:
        score: 0.8254203654264559
        chatter: 0.6838174489891239
        limit_hits: 11.366666666666667
      untuned:
        score: 0.8254203654264559
        chatter: 0.6838174489891239
        limit_hits: 11.366666666666667
    public:
      tuned: &id001
        score: 0.8185130826111503
        chatter: 0.6814761636835825
        limit_hits: 16.766666666666666
      untuned: *id001
    search:
      space:
        c_sky:
          low: 1000.0
          high: 100000.0
          scale: log
        base_damping:
          low: 0.0
          high: 1.0
          scale: linear
      fixed: {}
      sobol_points: 16
      chatter_limit: null
      passive_limit_hits: 14.5
      limit_hits_cap: 16.766666666666666
      candidates:
      - c_sky: 20000.0
        base_damping: 0.0
        score: 0.81851
        chatter: 0.68148
        limit_hits: 16.76667
      - c_sky: 0.0
        base_damping: 1.0
        score: 1.0
        chatter: 0.61151
        limit_hits: 14.5
      - c_sky: 1710.0
        base_damping: 0.5
        score: 0.91341
        chatter: 0.60501
        limit_hits: 10.86667
      - c_sky: 55400.0
        base_damping: 0.557
        score: 0.92345
        chatter: 0.60372
        limit_hits: 10.53333
      - c_sky: 25900.0
        base_damping: 0.216
        score: 0.85324
        chatter: 0.63147
        limit_hits: 15.13333
      - c_sky: 8360.0
        base_damping: 0.774
        score: 0.95983
        chatter: 0.60276
        limit_hits: 9.6
      - c_sky: 3310.0
        base_damping: 0.0479
        score: 0.81851
        chatter: 0.68148
        limit_hits: 16.76667
      - c_sky: 10100.0
        base_damping: 0.989
        score: 0.99063
        chatter: 0.60369
        limit_hits: 9.2
      - c_sky: 69300.0
        base_damping: 0.27
        score: 0.86565
        chatter: 0.62239
        limit_hits: 14.23333
      - c_sky: 2100.0
        base_damping: 0.71
        score: 0.94964
        chatter: 0.60269
        limit_hits: 9.56667
      - c_sky: 2740.0
        base_damping: 0.164
        score: 0.84092
        chatter: 0.64467
        limit_hits: 15.43333
      - c_sky: 91100.0
        base_damping: 0.846
        score: 0.97068
        chatter: 0.60298
        limit_hits: 9.56667
      - c_sky: 13600.0
        base_damping: 0.38
        score: 0.88951
        chatter: 0.61066
        limit_hits: 12.76667
      - c_sky: 4530.0
        base_damping: 0.563
        score: 0.92449
        chatter: 0.60365
        limit_hits: 10.46667
      - c_sky: 6430.0
        base_damping: 0.353
        score: 0.88386
        chatter: 0.61279
        limit_hits: 12.96667
      - c_sky: 19700.0
        base_damping: 0.668
        score: 0.9427
        chatter: 0.6028
        limit_hits: 9.56667
      - c_sky: 40900.0
        base_damping: 0.0739
        score: 0.82059
        chatter: 0.67808
        limit_hits: 16.36667
      - c_sky: 1260.0
        base_damping: 0.89
        score: 0.97709
        chatter: 0.60319
        limit_hits: 9.33333
