design:
  collar:
    height: 7.120701122966633
    kind: none
  meta:
    family: skirt
  pants:
    cuff: false
    cuff_length: 5.064093977337574
    ease: 9.617909120906905
    hem_width: 0.6251908736080447
    length: 0.6324481187320596
  skirt:
    circle: 0.8394369997531259
    darts: false
    flare: 10.35562038178839
    gather: 1.5919242712866122
    godet_width: 18.06967602630136
    kind: gores
    length: 73.64866059156319
    n_godets: 3
    n_gores: 15
    n_tiers: 2
    slit: false
  sleeve:
    cap_angle: 18.03617204115863
    cuff: none
    cuff_length: 4.976626429027657
    end_width: 0.5961521082361951
    length: 0.36190823368360514
    sleeveless: false
  top:
    armhole: quadratic
    armhole_depth: 0.43392327939965214
    ease: 14.578272788896772
    fitted: true
    length: 8.928305152762354
    neck_depth: 18.447259375783034
    neck_width: 5.33772081858787
    neckline: scoop
    strapless: true
  waistband:
    curved: true
    present: false
    width: 6.685795443802412
