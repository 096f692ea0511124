"""Pattern completion (paper §4.3): recover the latents of given panels, guide the flow's sampling
towards them, decode and stitch the garment (:mod:`.recover`, :mod:`.guide`, :mod:`.pipeline`),
and measure it against unguided sampling and retrieval (:mod:`.evaluate`)."""
