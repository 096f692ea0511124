design:
  collar:
    height: 4.136526530591487
    kind: none
  meta:
    family: dress
  pants:
    cuff: true
    cuff_length: 8.945599892060377
    ease: 15.519102638844686
    hem_width: 0.36127355694191854
    length: 0.931575172791211
  skirt:
    circle: 0.5673852685122889
    darts: true
    flare: 17.790883483909788
    gather: 1.1366518003745174
    godet_width: 22.35695315463912
    kind: pencil
    length: 86.86636122367338
    n_godets: 2
    n_gores: 7
    n_tiers: 2
    slit: false
  sleeve:
    cap_angle: 16.819880562086734
    cuff: none
    cuff_length: 10.602629564947165
    end_width: 0.8073233045954455
    length: 0.7935116760009905
    sleeveless: false
  top:
    armhole: quadratic
    armhole_depth: 0.17718088664458737
    ease: 10.207182960332766
    fitted: false
    length: 3.8250296160084853
    neck_depth: 12.053082089558568
    neck_width: 4.176337084469461
    neckline: crew
    strapless: false
  waistband:
    curved: false
    present: false
    width: 7.815981546960172
