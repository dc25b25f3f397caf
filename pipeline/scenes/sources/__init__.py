"""Where scene dumps come from: the registry (`registry.build_scene`), generated grids, MiniWorld renders; THOR dumps are read as they are."""
