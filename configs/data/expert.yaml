# Clean scripted-expert demonstrations only (what the success figures per task are measured on).
# lerobot-awac collect --config_path=configs/data/expert.yaml --env.task=Door --dataset.repo_id=local/door_expert
expert_episodes: 50
suboptimal_episodes: 0
seed: 0
