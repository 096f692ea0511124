design:
  collar:
    height: 8.035348401575769
    kind: none
  meta:
    family: top
  pants:
    cuff: false
    cuff_length: 9.802629934301219
    ease: 3.563382638320436
    hem_width: 0.5247848791581478
    length: 0.5868514992504
  skirt:
    circle: 0.7805777444900643
    darts: false
    flare: 29.298775318994824
    gather: 1.4147050936975742
    godet_width: 18.276743542066363
    kind: circle
    length: 93.18058216778775
    n_godets: 3
    n_gores: 7
    n_tiers: 2
    slit: false
  sleeve:
    cap_angle: 8.40487985449947
    cuff: band
    cuff_length: 10.752283175830875
    end_width: 0.7792304594214479
    length: 0.9783536859576396
    sleeveless: false
  top:
    armhole: cubic
    armhole_depth: 0.4032288944741337
    ease: 11.099432873820275
    fitted: false
    length: 21.504096937897764
    neck_depth: 16.416325591704737
    neck_width: 1.869683345663765
    neckline: v
    strapless: false
  waistband:
    curved: true
    present: true
    width: 5.835373501096793
