"""Share AWAC policies through the Hugging Face Hub: `lerobot-awac export` (offline) and `lerobot-awac push`.

| module | job |
|---|---|
| `checkpoint.py` | resolve `--policy.path` (pretrained_model, step folder, `last`, run folder) |
| `eval_info.py` | read lerobot-awac train's / lerobot-eval's `eval_info.json` into checked numbers |
| `dataset_info.py` | episodes, frames and sources of the training dataset, when it is on this machine |
| `facts.py` | everything the card may state, gathered from those files |
| `card.py` | render the README.md model card from the facts |
| `folder.py` | the files of an export (the Hub layout) |
| `loading.py` | load policy + processors as LeRobot does; check an export acts like its checkpoint |
| `export.py` | `lerobot-awac export`: atomic export |
| `push.py` | `lerobot-awac push`: upload with huggingface_hub |

Loading refusals (non-`awac` config, pickle weights, mismatched shapes) live in `AWACPolicy.from_pretrained`.
"""
