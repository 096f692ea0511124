design:
  collar:
    height: 4.025867730809523
    kind: none
  meta:
    family: skirt
  pants:
    cuff: false
    cuff_length: 3.911033230078221
    ease: 15.237829211495056
    hem_width: 0.6691343480334497
    length: 0.8485982667159937
  skirt:
    circle: 0.6393693106770197
    darts: true
    flare: 7.934764498909027
    gather: 1.5673423617445743
    godet_width: 30.252181352794
    kind: straight
    length: 44.44528609674287
    n_godets: 1
    n_gores: 7
    n_tiers: 3
    slit: false
  sleeve:
    cap_angle: 14.358115971950369
    cuff: flared
    cuff_length: 6.341319336718892
    end_width: 0.9414593894498477
    length: 0.8746229575589144
    sleeveless: false
  top:
    armhole: circle
    armhole_depth: 0.3173137780507176
    ease: 17.17692423675638
    fitted: false
    length: 18.23225140515836
    neck_depth: 20.787097571640516
    neck_width: 2.1694529507157734
    neckline: v
    strapless: false
  waistband:
    curved: false
    present: false
    width: 6.455048788908518
