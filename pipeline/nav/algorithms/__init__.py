"""Navigation training algorithms: advantage actor-critic (`a2c`) and behavioural cloning (`bc`)."""
