design:
  collar:
    height: 4.760935057557482
    kind: band
  meta:
    family: top
  pants:
    cuff: false
    cuff_length: 5.86440359867533
    ease: 6.31640557107267
    hem_width: 0.6092889184731785
    length: 0.8355158041702262
  skirt:
    circle: 0.46122315151418225
    darts: false
    flare: 0.13431796781009697
    gather: 1.2978185839675518
    godet_width: 18.44205035565401
    kind: gores
    length: 95.5133373830098
    n_godets: 1
    n_gores: 14
    n_tiers: 3
    slit: false
  sleeve:
    cap_angle: 14.65702587245463
    cuff: band
    cuff_length: 7.019554367867181
    end_width: 1.0060903056125219
    length: 0.6021694225309602
    sleeveless: false
  top:
    armhole: circle
    armhole_depth: 0.40352220483903445
    ease: 17.650602345024915
    fitted: true
    length: 25.704053683759927
    neck_depth: 11.202895241730367
    neck_width: 6.0437618306824845
    neckline: crew
    strapless: false
  waistband:
    curved: false
    present: false
    width: 8.17327401869288
