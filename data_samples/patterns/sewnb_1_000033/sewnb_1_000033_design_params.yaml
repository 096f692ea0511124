design:
  collar:
    height: 7.004693097096312
    kind: band
  meta:
    family: skirt
  pants:
    cuff: false
    cuff_length: 8.305855931761222
    ease: 15.84535163837767
    hem_width: 0.6707603125683422
    length: 0.856114534970959
  skirt:
    circle: 0.5417342784958589
    darts: true
    flare: 9.081745786881493
    gather: 1.496083019441084
    godet_width: 21.9818296037026
    kind: aline
    length: 38.15615731291638
    n_godets: 3
    n_gores: 6
    n_tiers: 3
    slit: true
  sleeve:
    cap_angle: 33.57495910910761
    cuff: none
    cuff_length: 3.285633189487573
    end_width: 1.0288582231064813
    length: 0.7856347843195843
    sleeveless: false
  top:
    armhole: quadratic
    armhole_depth: 0.23039887848521273
    ease: 13.439362251638375
    fitted: false
    length: 9.487266197650824
    neck_depth: 13.516966570160086
    neck_width: 3.2301333887323955
    neckline: crew
    strapless: false
  waistband:
    curved: false
    present: true
    width: 4.509815626408988
