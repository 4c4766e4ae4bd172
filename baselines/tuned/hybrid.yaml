# Tuned gains of the hybrid controller, per actuator mode, and the search behind them.
# Written by `python -m baselines.tune`: rerun it rather than editing by hand.
controller: hybrid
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
      c_sky: 69300.0
      c_gnd: 86.5
      alpha: 0.5
    held_out:
      tuned:
        score: 0.698978139175323
        chatter: 0.2420618227409337
        limit_hits: 0.0
      untuned:
        score: 0.7768885891650528
        chatter: 0.2074913394948948
        limit_hits: 0.0
    public:
      tuned:
        score: 0.6948974866393902
        chatter: 0.24142607360045132
        limit_hits: 1.3333333333333333
      untuned:
        score: 0.7783709558909324
        chatter: 0.20768071962901433
        limit_hits: 0.0
    search:
      space:
        c_sky:
          low: 1000.0
          high: 100000.0
          scale: log
        c_gnd:
          low: 10.0
          high: 30000.0
          scale: log
      fixed:
        alpha: 0.5
      sobol_points: 16
      chatter_limit: null
      passive_limit_hits: 14.5
      limit_hits_cap: 14.5
      candidates:
      - alpha: 0.7
        c_sky: 20000.0
        c_gnd: 4000.0
        score: 0.77837
        chatter: 0.20768
        limit_hits: 0.0
      - c_sky: 0.0
        c_gnd: 0.0
        alpha: 0.5
        score: 1.0
        chatter: 0.0
        limit_hits: 14.5
      - c_sky: 1710.0
        c_gnd: 546.0
        alpha: 0.5
        score: 0.97077
        chatter: 0.2851
        limit_hits: 8.16667
      - c_sky: 55400.0
        c_gnd: 868.0
        alpha: 0.5
        score: 0.71008
        chatter: 0.22062
        limit_hits: 1.13333
      - c_sky: 25900.0
        c_gnd: 56.4
        alpha: 0.5
        score: 0.74311
        chatter: 0.17007
        limit_hits: 0.76667
      - c_sky: 8360.0
        c_gnd: 4900.0
        alpha: 0.5
        score: 0.96347
        chatter: 0.5214
        limit_hits: 1.66667
      - c_sky: 3310.0
        c_gnd: 14.7
        alpha: 0.5
        score: 0.92254
        chatter: 0.12445
        limit_hits: 6.56667
      - c_sky: 10100.0
        c_gnd: 27400.0
        alpha: 0.5
        score: 1.32547
        chatter: 1.75389
        limit_hits: 41.46667
      - c_sky: 69300.0
        c_gnd: 86.5
        alpha: 0.5
        score: 0.6949
        chatter: 0.24143
        limit_hits: 1.33333
      - c_sky: 2100.0
        c_gnd: 2930.0
        alpha: 0.5
        score: 1.02962
        chatter: 0.6941
        limit_hits: 7.43333
      - c_sky: 2740.0
        c_gnd: 37.2
        alpha: 0.5
        score: 0.93439
        chatter: 0.12404
        limit_hits: 6.9
      - c_sky: 91100.0
        c_gnd: 8760.0
        alpha: 0.5
        score: 0.79558
        chatter: 0.34282
        limit_hits: 0.86667
      - c_sky: 13600.0
        c_gnd: 209.0
        alpha: 0.5
        score: 0.80525
        chatter: 0.14736
        limit_hits: 2.03333
      - c_sky: 4530.0
        c_gnd: 907.0
        alpha: 0.5
        score: 0.92298
        chatter: 0.21747
        limit_hits: 5.26667
      - c_sky: 6430.0
        c_gnd: 169.0
        alpha: 0.5
        score: 0.87554
        chatter: 0.13419
        limit_hits: 3.93333
      - c_sky: 19700.0
        c_gnd: 2100.0
        alpha: 0.5
        score: 0.80697
        chatter: 0.20307
        limit_hits: 0.5
      - c_sky: 40900.0
        c_gnd: 18.1
        alpha: 0.5
        score: 0.71048
        chatter: 0.19699
        limit_hits: 1.03333
      - c_sky: 1260.0
        c_gnd: 12400.0
        alpha: 0.5
        score: 1.37837
        chatter: 0.73786
        limit_hits: 90.73333
  semi_active:
    gains:
      c_sky: 72400.0
      c_gnd: 20.2
      base_damping: 0.0619
      alpha: 0.5
    held_out:
      tuned:
        score: 0.8152347802178211
        chatter: 0.6698105679871583
        limit_hits: 12.866666666666667
      untuned:
        score: 0.8234828546197729
        chatter: 0.6735802971409652
        limit_hits: 13.666666666666666
    public:
      tuned:
        score: 0.8085563127175794
        chatter: 0.6703552429910121
        limit_hits: 18.133333333333333
      untuned:
        score: 0.8184815062691595
        chatter: 0.6761157046923592
        limit_hits: 20.1
    search:
      space:
        c_sky:
          low: 1000.0
          high: 100000.0
          scale: log
        c_gnd:
          low: 10.0
          high: 30000.0
          scale: log
        base_damping:
          low: 0.0
          high: 1.0
          scale: linear
      fixed:
        alpha: 0.5
      sobol_points: 32
      chatter_limit: null
      passive_limit_hits: 14.5
      limit_hits_cap: 20.1
      candidates:
      - alpha: 0.7
        c_sky: 20000.0
        c_gnd: 4000.0
        base_damping: 0.0
        score: 0.81848
        chatter: 0.67612
        limit_hits: 20.1
      - c_sky: 0.0
        c_gnd: 0.0
        base_damping: 1.0
        alpha: 0.5
        score: 1.0
        chatter: 0.61151
        limit_hits: 14.5
      - c_sky: 1710.0
        c_gnd: 546.0
        base_damping: 0.889
        alpha: 0.5
        score: 0.97537
        chatter: 0.61499
        limit_hits: 12.33333
      - c_sky: 15500.0
        c_gnd: 1370.0
        base_damping: 0.454
        alpha: 0.5
        score: 0.85229
        chatter: 0.64709
        limit_hits: 14.36667
      - c_sky: 41800.0
        c_gnd: 42.9
        base_damping: 0.585
        alpha: 0.5
        score: 0.83537
        chatter: 0.64564
        limit_hits: 13.76667
      - c_sky: 3810.0
        c_gnd: 5930.0
        base_damping: 0.00929
        alpha: 0.5
        score: 1.40085
        chatter: 0.81179
        limit_hits: 600.8
      - c_sky: 5980.0
        c_gnd: 21.7
        base_damping: 0.3
        alpha: 0.5
        score: 0.93268
        chatter: 0.71057
        limit_hits: 72.33333
      - c_sky: 63200.0
        c_gnd: 24900.0
        base_damping: 0.857
        alpha: 0.5
        score: 0.9529
        chatter: 0.62098
        limit_hits: 9.23333
      - c_sky: 24200.0
        c_gnd: 100.0
        base_damping: 0.229
        alpha: 0.5
        score: 0.81697
        chatter: 0.67008
        limit_hits: 18.2
      - c_sky: 2590.0
        c_gnd: 2130.0
        base_damping: 0.676
        alpha: 0.5
        score: 0.99289
        chatter: 0.62942
        limit_hits: 36.03333
      - c_sky: 1990.0
        c_gnd: 50.5
        base_damping: 0.163
        alpha: 0.5
        score: 1.23249
        chatter: 0.78034
        limit_hits: 365.1
      - c_sky: 19100.0
        c_gnd: 7000.0
        base_damping: 0.743
        alpha: 0.5
        score: 0.95109
        chatter: 0.61541
        limit_hits: 8.96667
      - c_sky: 81200.0
        c_gnd: 219.0
        base_damping: 0.374
        alpha: 0.5
        score: 0.81712
        chatter: 0.659
        limit_hits: 16.2
      - c_sky: 7710.0
        c_gnd: 548.0
        base_damping: 0.783
        alpha: 0.5
        score: 0.91724
        chatter: 0.62218
        limit_hits: 9.9
      - c_sky: 4910.0
        c_gnd: 141.0
        base_damping: 0.527
        alpha: 0.5
        score: 0.91515
        chatter: 0.66324
        limit_hits: 31.3
      - c_sky: 53600.0
        c_gnd: 2980.0
        base_damping: 0.0682
        alpha: 0.5
        score: 0.81208
        chatter: 0.65984
        limit_hits: 16.93333
      - c_sky: 12100.0
        c_gnd: 12.0
        base_damping: 0.94
        alpha: 0.5
        score: 0.91921
        chatter: 0.62078
        limit_hits: 9.13333
      - c_sky: 1310.0
        c_gnd: 13900.0
        base_damping: 0.403
        alpha: 0.5
        score: 1.23747
        chatter: 0.74277
        limit_hits: 267.26667
      - c_sky: 1150.0
        c_gnd: 14.2
        base_damping: 0.701
        alpha: 0.5
        score: 0.98434
        chatter: 0.64297
        limit_hits: 45.43333
      - c_sky: 10400.0
        c_gnd: 14900.0
        base_damping: 0.141
        alpha: 0.5
        score: 1.08316
        chatter: 0.64642
        limit_hits: 64.5
      - c_sky: 47000.0
        c_gnd: 169.0
        base_damping: 0.773
        alpha: 0.5
        score: 0.84931
        chatter: 0.6424
        limit_hits: 11.96667
      - c_sky: 4220.0
        c_gnd: 3250.0
        base_damping: 0.322
        alpha: 0.5
        score: 1.02513
        chatter: 0.66693
        limit_hits: 99.63333
      - c_sky: 8830.0
        c_gnd: 298.0
        base_damping: 0.113
        alpha: 0.5
        score: 0.94712
        chatter: 0.73801
        limit_hits: 90.9
      - c_sky: 94700.0
        c_gnd: 870.0
        base_damping: 0.545
        alpha: 0.5
        score: 0.8248
        chatter: 0.65524
        limit_hits: 16.06667
      - c_sky: 21800.0
        c_gnd: 67.4
        base_damping: 0.416
        alpha: 0.5
        score: 0.82721
        chatter: 0.65471
        limit_hits: 15.16667
      - c_sky: 2310.0
        c_gnd: 10900.0
        base_damping: 0.989
        alpha: 0.5
        score: 1.05498
        chatter: 0.63969
        limit_hits: 33.26667
      - c_sky: 2960.0
        c_gnd: 92.2
        base_damping: 0.475
        alpha: 0.5
        score: 0.96918
        chatter: 0.67803
        limit_hits: 71.43333
      - c_sky: 28200.0
        c_gnd: 1780.0
        base_damping: 0.931
        alpha: 0.5
        score: 0.89618
        chatter: 0.62903
        limit_hits: 9.96667
      - c_sky: 72400.0
        c_gnd: 20.2
        base_damping: 0.0619
        alpha: 0.5
        score: 0.80856
        chatter: 0.67036
        limit_hits: 18.13333
      - c_sky: 6970.0
        c_gnd: 21100.0
        base_damping: 0.596
        alpha: 0.5
        score: 1.08855
        chatter: 0.66842
        limit_hits: 62.6
      - c_sky: 3340.0
        c_gnd: 27.5
        base_damping: 0.839
        alpha: 0.5
        score: 0.94291
        chatter: 0.62037
        limit_hits: 12.03333
      - c_sky: 35900.0
        c_gnd: 4440.0
        base_damping: 0.256
        alpha: 0.5
        score: 0.83616
        chatter: 0.64571
        limit_hits: 13.63333
      - c_sky: 13500.0
        c_gnd: 345.0
        base_damping: 0.627
        alpha: 0.5
        score: 0.86928
        chatter: 0.63774
        limit_hits: 12.76667
      - c_sky: 1470.0
        c_gnd: 1010.0
        base_damping: 0.216
        alpha: 0.5
        score: 1.23779
        chatter: 0.70751
        limit_hits: 363.43333
  semi_active_onoff:
    gains:
      alpha: 0.7
      c_sky: 20000.0
      c_gnd: 4000.0
      base_damping: 0.0
    held_out:
      tuned:
        score: 0.8507998995256075
        chatter: 0.6665137457202732
        limit_hits: 7.666666666666667
      untuned:
        score: 0.8507998995256075
        chatter: 0.6665137457202732
        limit_hits: 7.666666666666667
    public:
      tuned: &id001
        score: 0.8455242070038702
        chatter: 0.6685166784496585
        limit_hits: 13.2
      untuned: *id001
    search:
      space:
        c_sky:
          low: 1000.0
          high: 100000.0
          scale: log
        c_gnd:
          low: 10.0
          high: 30000.0
          scale: log
        base_damping:
          low: 0.0
          high: 1.0
          scale: linear
      fixed:
        alpha: 0.5
      sobol_points: 32
      chatter_limit: null
      passive_limit_hits: 14.5
      limit_hits_cap: 14.5
      candidates:
      - alpha: 0.7
        c_sky: 20000.0
        c_gnd: 4000.0
        base_damping: 0.0
        score: 0.84552
        chatter: 0.66852
        limit_hits: 13.2
      - c_sky: 0.0
        c_gnd: 0.0
        base_damping: 1.0
        alpha: 0.5
        score: 1.0
        chatter: 0.61151
        limit_hits: 14.5
      - c_sky: 1710.0
        c_gnd: 546.0
        base_damping: 0.889
        alpha: 0.5
        score: 0.98919
        chatter: 0.60131
        limit_hits: 9.03333
      - c_sky: 15500.0
        c_gnd: 1370.0
        base_damping: 0.454
        alpha: 0.5
        score: 0.9173
        chatter: 0.60326
        limit_hits: 10.6
      - c_sky: 41800.0
        c_gnd: 42.9
        base_damping: 0.585
        alpha: 0.5
        score: 0.9285
        chatter: 0.60325
        limit_hits: 10.33333
      - c_sky: 3810.0
        c_gnd: 5930.0
        base_damping: 0.00929
        alpha: 0.5
        score: 1.03077
        chatter: 0.63328
        limit_hits: 17.2
      - c_sky: 5980.0
        c_gnd: 21.7
        base_damping: 0.3
        alpha: 0.5
        score: 0.87298
        chatter: 0.61787
        limit_hits: 13.86667
      - c_sky: 63200.0
        c_gnd: 24900.0
        base_damping: 0.857
        alpha: 0.5
        score: 0.99047
        chatter: 0.60089
        limit_hits: 9.23333
      - c_sky: 24200.0
        c_gnd: 100.0
        base_damping: 0.229
        alpha: 0.5
        score: 0.85746
        chatter: 0.62846
        limit_hits: 15.06667
      - c_sky: 2590.0
        c_gnd: 2130.0
        base_damping: 0.676
        alpha: 0.5
        score: 1.00102
        chatter: 0.60258
        limit_hits: 8.33333
      - c_sky: 1990.0
        c_gnd: 50.5
        base_damping: 0.163
        alpha: 0.5
        score: 0.84497
        chatter: 0.6418
        limit_hits: 14.83333
      - c_sky: 19100.0
        c_gnd: 7000.0
        base_damping: 0.743
        alpha: 0.5
        score: 0.98235
        chatter: 0.59934
        limit_hits: 9.33333
      - c_sky: 81200.0
        c_gnd: 219.0
        base_damping: 0.374
        alpha: 0.5
        score: 0.88864
        chatter: 0.6111
        limit_hits: 12.73333
      - c_sky: 7710.0
        c_gnd: 548.0
        base_damping: 0.783
        alpha: 0.5
        score: 0.96519
        chatter: 0.6016
        limit_hits: 9.4
      - c_sky: 4910.0
        c_gnd: 141.0
        base_damping: 0.527
        alpha: 0.5
        score: 0.92104
        chatter: 0.60322
        limit_hits: 10.6
      - c_sky: 53600.0
        c_gnd: 2980.0
        base_damping: 0.0682
        alpha: 0.5
        score: 0.83497
        chatter: 0.67077
        limit_hits: 14.73333
      - c_sky: 12100.0
        c_gnd: 12.0
        base_damping: 0.94
        alpha: 0.5
        score: 0.9841
        chatter: 0.60343
        limit_hits: 9.33333
      - c_sky: 1310.0
        c_gnd: 13900.0
        base_damping: 0.403
        alpha: 0.5
        score: 1.08729
        chatter: 0.64026
        limit_hits: 71.76667
      - c_sky: 1150.0
        c_gnd: 14.2
        base_damping: 0.701
        alpha: 0.5
        score: 0.94916
        chatter: 0.6023
        limit_hits: 9.56667
      - c_sky: 10400.0
        c_gnd: 14900.0
        base_damping: 0.141
        alpha: 0.5
        score: 1.02044
        chatter: 0.6185
        limit_hits: 14.73333
      - c_sky: 47000.0
        c_gnd: 169.0
        base_damping: 0.773
        alpha: 0.5
        score: 0.95985
        chatter: 0.60267
        limit_hits: 9.56667
      - c_sky: 4220.0
        c_gnd: 3250.0
        base_damping: 0.322
        alpha: 0.5
        score: 0.99795
        chatter: 0.60314
        limit_hits: 8.1
      - c_sky: 8830.0
        c_gnd: 298.0
        base_damping: 0.113
        alpha: 0.5
        score: 0.83627
        chatter: 0.65636
        limit_hits: 15.73333
      - c_sky: 94700.0
        c_gnd: 870.0
        base_damping: 0.545
        alpha: 0.5
        score: 0.92211
        chatter: 0.60367
        limit_hits: 10.63333
      - c_sky: 21800.0
        c_gnd: 67.4
        base_damping: 0.416
        alpha: 0.5
        score: 0.89749
        chatter: 0.60835
        limit_hits: 12.26667
      - c_sky: 2310.0
        c_gnd: 10900.0
        base_damping: 0.989
        alpha: 0.5
        score: 1.00813
        chatter: 0.60452
        limit_hits: 9.3
      - c_sky: 2960.0
        c_gnd: 92.2
        base_damping: 0.475
        alpha: 0.5
        score: 0.91201
        chatter: 0.60445
        limit_hits: 11.03333
      - c_sky: 28200.0
        c_gnd: 1780.0
        base_damping: 0.931
        alpha: 0.5
        score: 0.98449
        chatter: 0.60295
        limit_hits: 9.2
      - c_sky: 72400.0
        c_gnd: 20.2
        base_damping: 0.0619
        alpha: 0.5
        score: 0.81822
        chatter: 0.68143
        limit_hits: 16.73333
      - c_sky: 6970.0
        c_gnd: 21100.0
        base_damping: 0.596
        alpha: 0.5
        score: 1.0336
        chatter: 0.60958
        limit_hits: 24.06667
      - c_sky: 3340.0
        c_gnd: 27.5
        base_damping: 0.839
        alpha: 0.5
        score: 0.96999
        chatter: 0.60285
        limit_hits: 9.56667
      - c_sky: 35900.0
        c_gnd: 4440.0
        base_damping: 0.256
        alpha: 0.5
        score: 0.89226
        chatter: 0.6176
        limit_hits: 11.0
      - c_sky: 13500.0
        c_gnd: 345.0
        base_damping: 0.627
        alpha: 0.5
        score: 0.93787
        chatter: 0.60234
        limit_hits: 10.03333
      - c_sky: 1470.0
        c_gnd: 1010.0
        base_damping: 0.216
        alpha: 0.5
        score: 0.99187
        chatter: 0.60471
        limit_hits: 8.56667
