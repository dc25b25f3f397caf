# Real AI2-THOR scene dumps placed by the user in data/thor/<name>.h5 (the study's six scenes).
# They are validated and used as they are (their ResNet-50 features included); the encoder
# setting is not applied to them.
source: thor
names: [bathroom_02, bathroom_03, bedroom_03, bedroom_04, living_room_03, living_room_08]
thor:
  dir: data/thor
