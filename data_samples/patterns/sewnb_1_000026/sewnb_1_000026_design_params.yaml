design:
  collar:
    height: 4.933141681830222
    kind: none
  meta:
    family: dress
  pants:
    cuff: false
    cuff_length: 5.63782203651415
    ease: 10.377624943472462
    hem_width: 0.3769106078606652
    length: 0.9501534972926168
  skirt:
    circle: 0.7234549424235703
    darts: true
    flare: 27.32656226206079
    gather: 1.2921356739091532
    godet_width: 34.95096186857855
    kind: pencil
    length: 97.46432416806881
    n_godets: 4
    n_gores: 13
    n_tiers: 2
    slit: true
  sleeve:
    cap_angle: 9.933060926382568
    cuff: none
    cuff_length: 9.7817545887891
    end_width: 0.9932237325393882
    length: 0.5102222892229912
    sleeveless: false
  top:
    armhole: cubic
    armhole_depth: 0.38498859884519276
    ease: 18.66561239048722
    fitted: true
    length: 9.622933641628567
    neck_depth: 4.308216917570556
    neck_width: 2.1128198927754624
    neckline: v
    strapless: false
  waistband:
    curved: false
    present: true
    width: 2.7300925448612707
