design:
  collar:
    height: 8.8346845888457
    kind: band
  meta:
    family: jumpsuit
  pants:
    cuff: true
    cuff_length: 6.083690871130972
    ease: 15.489776194090046
    hem_width: 0.4763239255341596
    length: 0.43061920906862516
  skirt:
    circle: 0.5958619469048063
    darts: true
    flare: 23.172916556415824
    gather: 1.1662053643016301
    godet_width: 27.170513778625004
    kind: aline
    length: 70.54043953689242
    n_godets: 4
    n_gores: 11
    n_tiers: 3
    slit: false
  sleeve:
    cap_angle: 32.44304245296276
    cuff: band
    cuff_length: 4.425421550529305
    end_width: 0.6210574999314324
    length: 0.456196629918618
    sleeveless: false
  top:
    armhole: cubic
    armhole_depth: 0.39437185487578064
    ease: 3.198812938900317
    fitted: true
    length: 12.151386326820028
    neck_depth: 5.16726017545105
    neck_width: 1.4319065599784617
    neckline: scoop
    strapless: false
  waistband:
    curved: false
    present: true
    width: 2.7310782222974406
