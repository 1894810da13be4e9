# The AWAC paper's proportions: a few expert demonstrations plus many suboptimal trajectories (25 + 500).
# lerobot-awac collect --config_path=configs/data/mixed.yaml --env.task=Lift \
#     --dataset.repo_id=local/lift_mixed --dataset.root=data/lift_mixed
expert_episodes: 25
suboptimal_episodes: 500
seed: 0
suboptimal:
  # 100 episodes each; the correlated-noise ones cycle through three noise levels
  sources: [correlated, detour, failed_grasp, hesitant, play]
  noise_levels: [0.1, 0.2, 0.3]
