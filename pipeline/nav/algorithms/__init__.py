"""Navigation training algorithms: advantage actor-critic (`a2c`), behavioural cloning (`bc`) and
DAgger (`dagger`), listed in `registry`."""
