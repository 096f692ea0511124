"""Pattern refitting to a new body (paper §4.2): targets by deformation transfer, the refit loss,
the latent and the control-point refits, and their evaluation."""
