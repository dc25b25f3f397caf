# The study's ResNet-50 (2048-d). Loads a torchvision-format state_dict you supply; never downloads.
name: resnet50
batch_size: 32
options:
  weights: data/weights/resnet50.pth
