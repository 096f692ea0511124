design:
  collar:
    height: 5.904650599194063
    kind: none
  meta:
    family: dress
  pants:
    cuff: true
    cuff_length: 3.6477514092188223
    ease: 5.185586853631467
    hem_width: 0.6223853222429236
    length: 0.4679213387986189
  skirt:
    circle: 0.8223839511924089
    darts: true
    flare: 9.486751887502496
    gather: 1.2499859539970197
    godet_width: 18.553951746451617
    kind: godet
    length: 49.17146547056974
    n_godets: 2
    n_gores: 7
    n_tiers: 3
    slit: true
  sleeve:
    cap_angle: 8.650429425751806
    cuff: none
    cuff_length: 9.896358471755704
    end_width: 0.565698504536054
    length: 0.5656416839469965
    sleeveless: false
  top:
    armhole: cubic
    armhole_depth: 0.28085181512128776
    ease: 16.52257919782244
    fitted: false
    length: 25.609324054873216
    neck_depth: 7.068539293114085
    neck_width: 1.7404433213303183
    neckline: crew
    strapless: false
  waistband:
    curved: false
    present: false
    width: 6.230405072453673
