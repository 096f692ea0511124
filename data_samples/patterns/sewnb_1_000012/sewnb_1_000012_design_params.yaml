design:
  collar:
    height: 8.515311804237616
    kind: none
  meta:
    family: skirt
  pants:
    cuff: false
    cuff_length: 5.592699309948549
    ease: 2.1887576011101904
    hem_width: 0.6024829694209756
    length: 0.3822016323934788
  skirt:
    circle: 0.7666435915406511
    darts: false
    flare: 14.26577975856347
    gather: 1.402225303168522
    godet_width: 32.10139188672375
    kind: aline
    length: 84.33089784700738
    n_godets: 2
    n_gores: 5
    n_tiers: 2
    slit: true
  sleeve:
    cap_angle: 6.361864435519422
    cuff: band
    cuff_length: 11.476404630334217
    end_width: 1.0368827390911115
    length: 0.11383698541859077
    sleeveless: true
  top:
    armhole: circle
    armhole_depth: 0.11056280765004009
    ease: 2.6523501242974294
    fitted: true
    length: 13.673505283805984
    neck_depth: 13.78991601783472
    neck_width: 3.3025283994233865
    neckline: crew
    strapless: false
  waistband:
    curved: false
    present: false
    width: 8.047573497289553
