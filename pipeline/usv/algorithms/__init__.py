"""USV learning algorithms: TRPO (`trpo`, with its Fisher-vector products in `fisher`) and GAIL (`gail`)."""
