"""Paper 4.1: sewing-pattern estimation from a single (rendered) image.

* :mod:`.pairs` - (image, pattern) pairs: drape, render four views into one sheet, split by garment;
* :mod:`.data` - the pairs with their patterns' tokens in the flow checkpoint's token space;
* :mod:`.train` - the image-conditioned flow (conditional flow matching + a panel-count head) and
  the regression baseline;
* :mod:`.estimate` - sampling, decoding and sewing estimates;
* :mod:`.evaluate` - Panel IoU, Trans/Rot L2, #Panel, #Edge, stitch P/R/F1, ours against
  the baseline and the VAE round-trip ceiling.

Commands: ``python -m sewnb pairs``, ``train estimate``, ``train regressor``, ``estimate``,
``evaluate estimate``. Notebook ``08_image_estimation``.
"""
