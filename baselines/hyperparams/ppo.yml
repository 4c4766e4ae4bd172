# PPO on HalfCarRoad-v0 (rl-zoo3 format: python -m rl_zoo3.train can read it too).
# One control step = 10 ms, an episode (the default A-B-C road, 300 m at
# 24.4 m/s) = 1230 steps; gamma = 0.99 looks ~1 s ahead, several body periods.
HalfCarRoad-v0:
  n_envs: 4
  n_timesteps: !!float 2e5
  policy: 'MlpPolicy'
  normalize: "{'norm_obs': True, 'norm_reward': True}"
  n_steps: 512
  batch_size: 128
  n_epochs: 10
  gamma: 0.99
  gae_lambda: 0.95
  learning_rate: !!float 3e-4
  clip_range: 0.2
  ent_coef: 0.0
  max_grad_norm: 0.5
  vf_coef: 0.5
  # A small initial std: white-noise forces of +-1 (3 kN) shake the seat hard.
  policy_kwargs: "dict(log_std_init=-1.5, ortho_init=True, net_arch=dict(pi=[64, 64], vf=[64, 64]))"
