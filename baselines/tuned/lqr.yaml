# Tuned gains of the lqr controller, per actuator mode, and the search behind them.
# Written by `python -m baselines.tune`: rerun it rather than editing by hand.
controller: lqr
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
      force: 0.0464
      force_rate: 1.69
      suspension_travel: 0.0808
    held_out:
      tuned:
        score: 0.6198691028210693
        chatter: 0.29060188118590224
        limit_hits: 8.3
      untuned:
        score: 0.5712400075843391
        chatter: 0.719757210840743
        limit_hits: 3.2333333333333334
    public:
      tuned:
        score: 0.6176595997614613
        chatter: 0.2912432905886945
        limit_hits: 8.733333333333333
      untuned:
        score: 0.568454870940106
        chatter: 0.717627212232701
        limit_hits: 3.566666666666667
    search:
      space:
        force:
          low: 0.003
          high: 0.3
          scale: log
        force_rate:
          low: 0.1
          high: 10.0
          scale: log
        suspension_travel:
          low: 0.01
          high: 1.0
          scale: log
      fixed: {}
      sobol_points: 32
      chatter_limit: 0.35
      passive_limit_hits: 14.5
      limit_hits_cap: 14.5
      candidates:
      - force: 0.3
        force_rate: 0.0
        suspension_travel: 0.05
        score: 0.56845
        chatter: 0.71763
        limit_hits: 3.56667
      - force: 0.00513
        force_rate: 0.999
        suspension_travel: 0.599
        score: 0.59893
        chatter: 0.36876
        limit_hits: 3.36667
      - force: 0.0464
        force_rate: 1.69
        suspension_travel: 0.0808
        score: 0.61766
        chatter: 0.29124
        limit_hits: 8.73333
      - force: 0.125
        force_rate: 0.231
        suspension_travel: 0.148
        score: 0.56882
        chatter: 0.53856
        limit_hits: 5.13333
      - force: 0.0114
        force_rate: 3.94
        suspension_travel: 0.0104
        score: 0.65269
        chatter: 0.15775
        limit_hits: 25.1
      - force: 0.0179
        force_rate: 0.156
        suspension_travel: 0.0398
        score: 0.54197
        chatter: 0.58709
        limit_hits: 13.76667
      - force: 0.19
        force_rate: 8.98
        suspension_travel: 0.518
        score: 0.69166
        chatter: 0.1934
        limit_hits: 2.3
      - force: 0.0727
        force_rate: 0.377
        suspension_travel: 0.0287
        score: 0.57233
        chatter: 0.4711
        limit_hits: 8.56667
      - force: 0.00776
        force_rate: 2.19
        suspension_travel: 0.225
        score: 0.62417
        chatter: 0.26829
        limit_hits: 8.1
      - force: 0.00597
        force_rate: 0.254
        suspension_travel: 0.0211
        score: 0.55939
        chatter: 0.46552
        limit_hits: 17.96667
      - force: 0.0572
        force_rate: 4.33
        suspension_travel: 0.306
        score: 0.6535
        chatter: 0.22805
        limit_hits: 3.66667
      - force: 0.244
        force_rate: 0.591
        suspension_travel: 0.0561
        score: 0.60668
        chatter: 0.41656
        limit_hits: 3.4
      - force: 0.0231
        force_rate: 1.0
        suspension_travel: 0.368
        score: 0.59896
        chatter: 0.36323
        limit_hits: 4.16667
      - force: 0.0147
        force_rate: 0.458
        suspension_travel: 0.113
        score: 0.57131
        chatter: 0.43849
        limit_hits: 11.1
      - force: 0.161
        force_rate: 2.65
        suspension_travel: 0.0137
        score: 0.64274
        chatter: 0.2667
        limit_hits: 4.06667
      - force: 0.0364
        force_rate: 0.111
        suspension_travel: 0.758
        score: 0.54276
        chatter: 0.67658
        limit_hits: 3.46667
      - force: 0.00394
        force_rate: 6.41
        suspension_travel: 0.064
        score: 0.66669
        chatter: 0.13929
        limit_hits: 21.3
      - force: 0.00344
        force_rate: 0.122
        suspension_travel: 0.253
        score: 0.53252
        chatter: 0.66124
        limit_hits: 8.3
      - force: 0.0313
        force_rate: 6.68
        suspension_travel: 0.0192
        score: 0.6674
        chatter: 0.15581
        limit_hits: 14.76667
      - force: 0.141
        force_rate: 0.508
        suspension_travel: 0.351
        score: 0.59234
        chatter: 0.44205
        limit_hits: 3.33333
      - force: 0.0127
        force_rate: 2.78
        suspension_travel: 0.044
        score: 0.6353
        chatter: 0.20494
        limit_hits: 14.86667
      - force: 0.0265
        force_rate: 0.704
        suspension_travel: 0.0168
        score: 0.58724
        chatter: 0.36382
        limit_hits: 13.4
      - force: 0.284
        force_rate: 1.3
        suspension_travel: 0.123
        score: 0.63259
        chatter: 0.33638
        limit_hits: 3.06667
      - force: 0.0653
        force_rate: 0.3
        suspension_travel: 0.068
        score: 0.56515
        chatter: 0.50474
        limit_hits: 8.26667
      - force: 0.00694
        force_rate: 5.6
        suspension_travel: 0.95
        score: 0.66456
        chatter: 0.22014
        limit_hits: 2.26667
      - force: 0.00887
        force_rate: 0.359
        suspension_travel: 0.0892
        score: 0.56371
        chatter: 0.46308
        limit_hits: 13.0
      - force: 0.0846
        force_rate: 1.97
        suspension_travel: 0.727
        score: 0.63118
        chatter: 0.30133
        limit_hits: 2.46667
      - force: 0.217
        force_rate: 0.15
        suspension_travel: 0.0133
        score: 0.57431
        chatter: 0.57106
        limit_hits: 4.36667
      - force: 0.0209
        force_rate: 8.17
        suspension_travel: 0.155
        score: 0.67367
        chatter: 0.16258
        limit_hits: 9.66667
      - force: 0.01
        force_rate: 0.179
        suspension_travel: 0.477
        score: 0.54554
        chatter: 0.60545
        limit_hits: 4.26667
      - force: 0.108
        force_rate: 3.33
        suspension_travel: 0.0325
        score: 0.64632
        chatter: 0.24216
        limit_hits: 5.73333
      - force: 0.0405
        force_rate: 0.766
        suspension_travel: 0.18
        score: 0.59076
        chatter: 0.38685
        limit_hits: 7.33333
      - force: 0.0044
        force_rate: 1.42
        suspension_travel: 0.027
        score: 0.61733
        chatter: 0.23475
        limit_hits: 20.8
  semi_active:
    gains:
      force: 0.3
      force_rate: 0.0
      suspension_travel: 0.05
    held_out:
      tuned:
        score: 0.8221807493414117
        chatter: 0.7083780095540632
        limit_hits: 36.6
      untuned:
        score: 0.8221807493414117
        chatter: 0.7083780095540632
        limit_hits: 36.6
    public:
      tuned: &id001
        score: 0.8139881115383603
        chatter: 0.7103637586076255
        limit_hits: 37.46666666666667
      untuned: *id001
    search:
      space:
        force:
          low: 0.003
          high: 0.3
          scale: log
        force_rate:
          low: 0.01
          high: 10.0
          scale: log
        suspension_travel:
          low: 0.01
          high: 1.0
          scale: log
      fixed: {}
      sobol_points: 16
      chatter_limit: null
      passive_limit_hits: 14.5
      limit_hits_cap: 37.46666666666667
      candidates:
      - force: 0.3
        force_rate: 0.0
        suspension_travel: 0.05
        score: 0.81399
        chatter: 0.71036
        limit_hits: 37.46667
      - force: 0.00513
        force_rate: 0.316
        suspension_travel: 0.599
        score: 0.81397
        chatter: 0.68511
        limit_hits: 41.66667
      - force: 0.0464
        force_rate: 0.698
        suspension_travel: 0.0808
        score: 0.84163
        chatter: 0.67506
        limit_hits: 55.2
      - force: 0.125
        force_rate: 0.0351
        suspension_travel: 0.148
        score: 0.81667
        chatter: 0.73347
        limit_hits: 48.23333
      - force: 0.0114
        force_rate: 2.47
        suspension_travel: 0.0104
        score: 0.88838
        chatter: 0.66901
        limit_hits: 91.0
      - force: 0.0179
        force_rate: 0.0195
        suspension_travel: 0.0398
        score: 0.85981
        chatter: 0.79097
        limit_hits: 103.5
      - force: 0.19
        force_rate: 8.51
        suspension_travel: 0.518
        score: 0.86497
        chatter: 0.63953
        limit_hits: 26.03333
      - force: 0.0727
        force_rate: 0.0732
        suspension_travel: 0.0287
        score: 0.8314
        chatter: 0.73268
        limit_hits: 61.73333
      - force: 0.00776
        force_rate: 1.02
        suspension_travel: 0.225
        score: 0.84253
        chatter: 0.66958
        limit_hits: 51.96667
      - force: 0.00597
        force_rate: 0.0404
        suspension_travel: 0.0211
        score: 0.8885
        chatter: 0.77687
        limit_hits: 139.03333
      - force: 0.0572
        force_rate: 2.85
        suspension_travel: 0.306
        score: 0.846
        chatter: 0.65471
        limit_hits: 39.56667
      - force: 0.244
        force_rate: 0.144
        suspension_travel: 0.0561
        score: 0.81744
        chatter: 0.68625
        limit_hits: 38.66667
      - force: 0.0231
        force_rate: 0.316
        suspension_travel: 0.368
        score: 0.82114
        chatter: 0.68702
        limit_hits: 46.6
      - force: 0.0147
        force_rate: 0.098
        suspension_travel: 0.113
        score: 0.84333
        chatter: 0.73757
        limit_hits: 79.33333
      - force: 0.161
        force_rate: 1.36
        suspension_travel: 0.0137
        score: 0.83789
        chatter: 0.66031
        limit_hits: 40.46667
      - force: 0.0364
        force_rate: 0.0117
        suspension_travel: 0.758
        score: 0.80518
        chatter: 0.77197
        limit_hits: 41.46667
      - force: 0.00394
        force_rate: 5.14
        suspension_travel: 0.064
        score: 0.88612
        chatter: 0.66065
        limit_hits: 71.2
