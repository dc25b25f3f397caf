import os

os.environ.setdefault("PYGLET_HEADLESS", "true")
os.environ.setdefault("PIPELINE_THREADS", "1")

import torch  # noqa: E402

torch.set_num_threads(1)
