design:
  collar:
    height: 6.220478321003236
    kind: none
  meta:
    family: skirt
  pants:
    cuff: false
    cuff_length: 5.997334128054447
    ease: 6.808002805506053
    hem_width: 0.6372499025078628
    length: 0.41407024163401623
  skirt:
    circle: 0.45164169107517776
    darts: true
    flare: 16.39704706943398
    gather: 1.20298053777795
    godet_width: 13.644773887692596
    kind: straight
    length: 41.112724803322294
    n_godets: 2
    n_gores: 8
    n_tiers: 3
    slit: true
  sleeve:
    cap_angle: 13.149430009106638
    cuff: flared
    cuff_length: 3.5173162227034194
    end_width: 0.5616753601796901
    length: 0.4402808589778028
    sleeveless: false
  top:
    armhole: quadratic
    armhole_depth: 0.25110410300271163
    ease: 17.01043999204548
    fitted: true
    length: 16.793640994246545
    neck_depth: 9.497345150723092
    neck_width: 3.068176694118997
    neckline: v
    strapless: false
  waistband:
    curved: true
    present: true
    width: 3.9377858904648875
