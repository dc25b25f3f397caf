# Six procedural indoor rooms built and rendered headless with Farama's MiniWorld, standing in
# for the study's AI2-THOR scenes (same names and about the same number of states).
source: miniworld
names: [bathroom_02, bathroom_03, bedroom_03, bedroom_04, living_room_03, living_room_08]
miniworld:
  seed: 0
  image_size: [224, 224]     # rendered view, height x width: the encoder's input (THOR: 300 x 400)
  fov_deg: 90.0              # horizontal field of view (AI2-THOR's default)
  cam_height: 1.5
  # Paint a non-repeating band along every wall: MiniWorld's wall textures repeat every metre, so
  # facing a wall from 0.25 m looks the same a period apart (8-14 % of the default scenes' states had
  # a pixel-identical twin; with the panels none). Same rooms, states and graph either way.
  # true (= stripes): coloured stripes | glyphs: tiles, each with its own pattern and a shape | false (= none)
  wall_panels: true
