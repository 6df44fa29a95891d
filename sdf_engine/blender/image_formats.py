"""Choosing output formats across Blender versions: 5.0 filters file formats by a new
`media_type` ('IMAGE', 'MULTI_LAYER_IMAGE'), which 4.x does not have."""


def use_multilayer_exr(image_settings) -> None:
    if hasattr(image_settings, "media_type"):
        image_settings.media_type = 'MULTI_LAYER_IMAGE'
    image_settings.file_format = 'OPEN_EXR_MULTILAYER'
    image_settings.color_depth = '32'
    image_settings.exr_codec = 'ZIP'


def use_png(image_settings) -> None:
    if hasattr(image_settings, "media_type"):
        image_settings.media_type = 'IMAGE'
    image_settings.file_format = 'PNG'
    image_settings.color_depth = '8'
