design:
  collar:
    height: 7.506418311666707
    kind: none
  meta:
    family: dress
  pants:
    cuff: true
    cuff_length: 9.858173108545259
    ease: 8.763496447577197
    hem_width: 0.6596774092072378
    length: 0.9793096393510042
  skirt:
    circle: 0.5750512748803025
    darts: true
    flare: 23.733108756751292
    gather: 1.4264525389431404
    godet_width: 31.402120636867963
    kind: straight
    length: 53.99931317554805
    n_godets: 2
    n_gores: 11
    n_tiers: 2
    slit: true
  sleeve:
    cap_angle: 19.938467615916146
    cuff: none
    cuff_length: 3.721952780578623
    end_width: 1.0609702797349745
    length: 0.7206603103806271
    sleeveless: false
  top:
    armhole: circle
    armhole_depth: 0.17937872804855928
    ease: 13.606062796430871
    fitted: true
    length: 17.263298241991155
    neck_depth: 9.365086132458991
    neck_width: 1.2413926216885123
    neckline: crew
    strapless: false
  waistband:
    curved: true
    present: true
    width: 3.7663846551693334
