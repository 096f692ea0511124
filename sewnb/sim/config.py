"""The drape's settings (:class:`DrapeConfig`): material, time stepping, contact, seams, welds and
the static test. One object configures the solver (:mod:`sewnb.sim.cloth`), its energy
(:mod:`sewnb.sim.energy`) and the entry points (:mod:`sewnb.sim.drape`); every field can be set from
the command line (``python -m sewnb drape --set name=value``).
"""
from __future__ import annotations

from dataclasses import dataclass

from .placement import WrapConfig


@dataclass
class DrapeConfig:
    """Every setting of a drape (cm, g, s). The measured effect of the non-obvious defaults, and of
    the values tried against them, is recorded in ``benchmarks/RESULTS.md`` ("Drape")."""

    resolution: float = 2.0    # cm, panel triangulation
    density: float = 0.02      # g / cm^2 (200 g/m^2)
    stretch: float = 5.0e4     # k_s, g / s^2 (softer than real cloth: PD converges in few iterations)
    # k_b, g cm^2 / s^2: gravity bending length (k_b / rho g)^(1/3) = 11.5 cm. Real cloth has 2-4 cm,
    # but softer cloth crumples at the 2 cm triangle scale and folds through itself; much stiffer
    # (3e5, 25 cm) makes short sleeves stand out from the arm like card.
    bend: float = 3.0e4
    seam: float = 5.0e5        # k_seam per constraint, g / s^2
    # smallest principal stretch the cloth takes for free (elastic.strain_target): 1 is
    # as-rigid-as-possible (compression resisted like stretch); below 1 triangles may shrink to it
    # at no cost, as real cloth buckles below the mesh scale (0.7 and 0.85 drape fewer garments).
    compression: float = 1.0
    # strain limiting (ClothSolver.limit_strain): after each global solve, triangles stretched
    # beyond this (largest principal stretch) are scaled back to it; 0: off (1.3 opens more seams).
    max_stretch: float = 0.0
    attach: float = 2.0e4      # attachment spring, g / s^2
    gravity: float = 981.0     # cm / s^2
    dt: float = 1 / 30         # s per frame (what the static test, damping, close_speed and max_step count)
    # implicit-Euler steps of dt / substeps per frame. Two hold a strip over a thin bar better (the
    # capstan test), but drape fewer garments at 3.5x the time.
    substeps: int = 1
    damping: float = 0.5       # fraction of velocity removed per frame (quasi-static settling)
    iterations: int = 5        # local/global iterations per frame
    # cm, collision offset eps: ~0.75 resolution, so the chords of stretched 2 cm edges stay outside
    # a curved body
    thickness: float = 1.5
    # cm: the offset of sleeve and cuff vertices (placement.contact_offsets): around a 3-5 cm arm,
    # 1.5 cm would add 9.4 cm to the girth a sleeve must reach
    sleeve_thickness: float = 0.5
    offset_ramp: float = 0.25  # cm of offset per cm of cloth from a sleeve to `thickness` (0: a step at the armhole)
    # cm: the cloth collides with the body closed by a ball of this radius (SDFGrid.closed): slits
    # narrower than twice the offset (between the thighs) have no position at the offset from both
    # walls (0: off)
    body_closing: float = 1.5
    friction: float = 0.5      # Coulomb coefficient
    close_speed: float = 1.5   # cm per frame, seam closing
    max_step: float = 2.0      # cm, displacement cap per frame
    min_close_frames: int = 15
    # cm: only vertices farther than thickness + this from the body at a frame's start are rewound
    # to where they crossed it (continuous collision)
    ccd_margin: float = 0.25
    # cm: vertices starting deeper than this inside the body pass through it while the seams close
    # (0: off)
    free_depth: float = 1.5
    # cm: while closing, a seam row whose gap midpoint is at most this deep inside the body (a
    # shoulder) passes through it (0: off)
    seam_pass_depth: float = 4.0
    self_distance: float = 1.5  # cm: cloth-cloth repulsion between vertices > 2 rings apart (0: off)
    # push cloth-cloth pairs apart along their separation at the step's start, so they cannot swap
    # sides within a step (off: no measurable gain on GCD garments)
    self_sided: bool = False
    weld_distance: float = 1.5  # cm: stitched pairs this close are welded (start, and when seams closed); 0: off
    # when the seams have closed, weld every stitched vertex pair however far apart, as
    # GarmentCodeData welds them all before it simulates (weld.weld_groups: except pairs that would
    # collapse a triangle; rows ending inside an edge stay springs; needs weld_distance > 0)
    weld_all: bool = True
    reweld_every: int = 30     # frames: after closing, weld pairs that came within weld_distance since (0: once)
    prewrap: bool = True       # wrap the flat panels around the body first (sewnb.sim.prewrap)
    # cm: bend each wrapped sleeve's armhole onto the bodice's over this length of sleeve
    # (WrapConfig.armhole_bend; 0: off); it drapes more of the GCD garments whose sleeves start
    # crossing the bodice
    armhole_bend: float = WrapConfig.armhole_bend
    # cm: the most the pre-wrap lifts the garment so that its bodice can be bent over the shoulders
    # (WrapConfig.max_lift)
    max_lift: float = WrapConfig.max_lift
    pants_apart: bool = True   # garments with pants go on the legs-apart pose (body.drape_body)
    # GarmentCodeData allows 2,400 frames before it calls a drape not static; edge contact settles
    # slower than point contact
    max_frames: int = 2400
    static_move: float = 0.03  # cm per 1/30 s (GarmentCodeData: per frame), scaled by dt
    static_fraction: float = 0.015
    static_frames: int = 3
    # the body's support enters the global step as accumulated contact forces
    # (ClothSolver._contact_forces)
    contact_forces: bool = True
    contact_release: float = 1.0  # cm beyond its offset at which a vertex's contact force is dropped
    # cm: cloth edges whose midpoint/quarter points are closer than this to the body (both ends
    # outside it) are pushed out whole, with friction, and (with contact_forces) held off it by
    # accumulated forces in the global solve (ClothSolver.edge_contact_forces); < 0: off. With
    # weld_all and 2,400 frames it drapes 190/200 generated and 299/357 GCD garments against
    # 170/200 and 286/357 with all three off, at 2-3x the time per garment.
    edge_contact: float = 0.25
    collision_penalty: float = 1.0e5  # k_c of the differentiable energy
