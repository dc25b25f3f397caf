"""Navigation training algorithms: advantage actor-critic (`a2c`), behavioural cloning (`bc`),
DAgger (`dagger`) and GAIL (`gail`), listed in `registry`; their optimisers are `pipeline.nav.optim`."""
