# ImageNet-pretrained EfficientNet-Lite0 (weights ship inside a PyPI wheel); 1280-d features.
# The honest stand-in for the study's ResNet-50: never labelled "ResNet" anywhere.
name: efficientnet_lite0
batch_size: 64
options: {}
