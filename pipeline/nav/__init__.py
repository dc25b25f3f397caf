"""Target-driven navigation: batched environment, Zhu's siamese actor-critic, A2C, BC, schedules.

Pure library code: nothing here reads params.yaml or knows the file layout (see
``pipeline.stages.datasets`` and ``pipeline.stages.train`` for the shells).
"""
