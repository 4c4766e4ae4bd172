# Tuned gains of the groundhook controller, per actuator mode, and the search behind them.
# Written by `python -m baselines.tune`: rerun it rather than editing by hand.
controller: groundhook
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
      c_gnd: 0.0
    held_out:
      tuned:
        score: 1.0
        chatter: 0.0
        limit_hits: 9.166666666666666
      untuned:
        score: 1.0612349205810987
        chatter: 0.6209684457199972
        limit_hits: 17.033333333333335
    public:
      tuned:
        score: 1.0
        chatter: 0.0
        limit_hits: 14.5
      untuned:
        score: 1.0612820745012495
        chatter: 0.6190368224906102
        limit_hits: 25.733333333333334
    search:
      space:
        c_gnd:
          low: 10.0
          high: 30000.0
          scale: log
      fixed: {}
      sobol_points: 16
      chatter_limit: null
      passive_limit_hits: 14.5
      limit_hits_cap: 25.733333333333334
      candidates:
      - c_gnd: 1000.0
        score: 1.06128
        chatter: 0.61904
        limit_hits: 25.73333
      - c_gnd: 0.0
        score: 1.0
        chatter: 0.0
        limit_hits: 14.5
      - c_gnd: 25.4
        score: 1.0015
        chatter: 0.6152
        limit_hits: 14.66667
      - c_gnd: 27000.0
        score: 1.4898
        chatter: 1.73827
        limit_hits: 228.76667
      - c_gnd: 1990.0
        score: 1.1262
        chatter: 0.62391
        limit_hits: 41.43333
      - c_gnd: 95.7
        score: 1.00568
        chatter: 0.61545
        limit_hits: 15.36667
      - c_gnd: 359.0
        score: 1.0215
        chatter: 0.61642
        limit_hits: 16.96667
      - c_gnd: 993.0
        score: 1.06084
        chatter: 0.61901
        limit_hits: 25.56667
      - c_gnd: 5030.0
        score: 1.35015
        chatter: 0.65314
        limit_hits: 104.46667
      - c_gnd: 34.5
        score: 1.00204
        chatter: 0.61523
        limit_hits: 14.76667
      - c_gnd: 56.2
        score: 1.00333
        chatter: 0.61531
        limit_hits: 14.9
      - c_gnd: 8150.0
        score: 1.61608
        chatter: 0.74557
        limit_hits: 165.93333
      - c_gnd: 616.0
        score: 1.03724
        chatter: 0.61743
        limit_hits: 20.6
      - c_gnd: 220.0
        score: 1.01311
        chatter: 0.6159
        limit_hits: 15.9
      - c_gnd: 159.0
        score: 1.00946
        chatter: 0.61568
        limit_hits: 15.83333
      - c_gnd: 3360.0
        score: 1.22327
        chatter: 0.63334
        limit_hits: 68.8
      - c_gnd: 16100.0
        score: 1.5807
        chatter: 1.67267
        limit_hits: 226.73333
      - c_gnd: 15.2
        score: 1.0009
        chatter: 0.61516
        limit_hits: 14.63333
  semi_active:
    gains:
      c_gnd: 0.0
      base_damping: 1.0
    held_out:
      tuned:
        score: 1.0
        chatter: 0.6133788690223888
        limit_hits: 9.166666666666666
      untuned:
        score: 1.9648821455115046
        chatter: 1.0878852891283632
        limit_hits: 2417.233333333333
    public:
      tuned:
        score: 1.0
        chatter: 0.6115086407812479
        limit_hits: 14.5
      untuned:
        score: 2.0204784532858806
        chatter: 1.0827720739643136
        limit_hits: 2080.266666666667
    search:
      space:
        c_gnd:
          low: 10.0
          high: 30000.0
          scale: log
        base_damping:
          low: 0.0
          high: 1.0
          scale: linear
      fixed: {}
      sobol_points: 16
      chatter_limit: null
      passive_limit_hits: 14.5
      limit_hits_cap: 2080.266666666667
      candidates:
      - c_gnd: 1000.0
        base_damping: 0.0
        score: 2.02048
        chatter: 1.08277
        limit_hits: 2080.26667
      - c_gnd: 0.0
        base_damping: 1.0
        score: 1.0
        chatter: 0.61151
        limit_hits: 14.5
      - c_gnd: 25.4
        base_damping: 0.5
        score: 1.09996
        chatter: 0.66668
        limit_hits: 165.46667
      - c_gnd: 10700.0
        base_damping: 0.557
        score: 1.20503
        chatter: 0.75527
        limit_hits: 226.03333
      - c_gnd: 2870.0
        base_damping: 0.216
        score: 1.51076
        chatter: 0.85677
        limit_hits: 782.8
      - c_gnd: 401.0
        base_damping: 0.774
        score: 1.03741
        chatter: 0.64218
        limit_hits: 60.6
      - c_gnd: 80.1
        base_damping: 0.0479
        score: 1.94961
        chatter: 0.81736
        limit_hits: 1913.83333
      - c_gnd: 556.0
        base_damping: 0.989
        score: 1.02426
        chatter: 0.61383
        limit_hits: 21.16667
      - c_gnd: 15900.0
        base_damping: 0.27
        score: 1.28096
        chatter: 0.82032
        limit_hits: 358.2
      - c_gnd: 36.4
        base_damping: 0.71
        score: 1.02689
        chatter: 0.6429
        limit_hits: 74.33333
      - c_gnd: 57.9
        base_damping: 0.164
        score: 1.55378
        chatter: 0.72402
        limit_hits: 965.23333
      - c_gnd: 25500.0
        base_damping: 0.846
        score: 1.17743
        chatter: 0.77554
        limit_hits: 170.8
      - c_gnd: 933.0
        base_damping: 0.38
        score: 1.24954
        chatter: 0.74675
        limit_hits: 336.33333
      - c_gnd: 138.0
        base_damping: 0.563
        score: 1.07753
        chatter: 0.66399
        limit_hits: 130.36667
      - c_gnd: 255.0
        base_damping: 0.353
        score: 1.23186
        chatter: 0.70837
        limit_hits: 338.7
      - c_gnd: 1770.0
        base_damping: 0.668
        score: 1.12086
        chatter: 0.67876
        limit_hits: 115.43333
      - c_gnd: 6350.0
        base_damping: 0.0739
        score: 1.6135
        chatter: 0.87096
        limit_hits: 994.56667
      - c_gnd: 14.9
        base_damping: 0.89
        score: 1.00323
        chatter: 0.62302
        limit_hits: 31.1
  semi_active_onoff:
    gains:
      c_gnd: 0.0
      base_damping: 1.0
    held_out:
      tuned:
        score: 1.0
        chatter: 0.6133788690223888
        limit_hits: 9.166666666666666
      untuned:
        score: 1.2222359366006699
        chatter: 0.8411682270818136
        limit_hits: 179.83333333333334
    public:
      tuned:
        score: 1.0
        chatter: 0.6115086407812479
        limit_hits: 14.5
      untuned:
        score: 1.2153030655467552
        chatter: 0.8358494679526288
        limit_hits: 227.83333333333334
    search:
      space:
        c_gnd:
          low: 10.0
          high: 30000.0
          scale: log
        base_damping:
          low: 0.0
          high: 1.0
          scale: linear
      fixed: {}
      sobol_points: 16
      chatter_limit: null
      passive_limit_hits: 14.5
      limit_hits_cap: 227.83333333333334
      candidates:
      - c_gnd: 1000.0
        base_damping: 0.0
        score: 1.2153
        chatter: 0.83585
        limit_hits: 227.83333
      - c_gnd: 0.0
        base_damping: 1.0
        score: 1.0
        chatter: 0.61151
        limit_hits: 14.5
      - c_gnd: 25.4
        base_damping: 0.5
        score: 1.08287
        chatter: 0.63023
        limit_hits: 65.53333
      - c_gnd: 10700.0
        base_damping: 0.557
        score: 1.07224
        chatter: 0.62381
        limit_hits: 55.6
      - c_gnd: 2870.0
        base_damping: 0.216
        score: 1.15742
        chatter: 0.71848
        limit_hits: 147.03333
      - c_gnd: 401.0
        base_damping: 0.774
        score: 1.03655
        chatter: 0.61041
        limit_hits: 30.66667
      - c_gnd: 80.1
        base_damping: 0.0479
        score: 1.2153
        chatter: 0.83585
        limit_hits: 227.83333
      - c_gnd: 556.0
        base_damping: 0.989
        score: 1.01054
        chatter: 0.60547
        limit_hits: 10.6
      - c_gnd: 15900.0
        base_damping: 0.27
        score: 1.14104
        chatter: 0.69127
        limit_hits: 126.76667
      - c_gnd: 36.4
        base_damping: 0.71
        score: 1.04585
        chatter: 0.61288
        limit_hits: 34.73333
      - c_gnd: 57.9
        base_damping: 0.164
        score: 1.17674
        chatter: 0.75246
        limit_hits: 165.83333
      - c_gnd: 25500.0
        base_damping: 0.846
        score: 1.02677
        chatter: 0.60834
        limit_hits: 23.06667
      - c_gnd: 933.0
        base_damping: 0.38
        score: 1.10789
        chatter: 0.6527
        limit_hits: 94.23333
      - c_gnd: 138.0
        base_damping: 0.563
        score: 1.07082
        chatter: 0.6232
        limit_hits: 54.83333
      - c_gnd: 255.0
        base_damping: 0.353
        score: 1.11589
        chatter: 0.66039
        limit_hits: 98.6
      - c_gnd: 1770.0
        base_damping: 0.668
        score: 1.05234
        chatter: 0.61522
        limit_hits: 39.83333
      - c_gnd: 6350.0
        base_damping: 0.0739
        score: 1.21287
        chatter: 0.82962
        limit_hits: 220.93333
      - c_gnd: 14.9
        base_damping: 0.89
        score: 1.02146
        chatter: 0.60731
        limit_hits: 18.6
