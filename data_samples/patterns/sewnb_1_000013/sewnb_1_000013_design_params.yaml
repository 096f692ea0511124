design:
  collar:
    height: 3.963752620389929
    kind: hood
  meta:
    family: jumpsuit
  pants:
    cuff: true
    cuff_length: 6.778901326409105
    ease: 10.878117272091622
    hem_width: 0.48673233701145335
    length: 0.5986154712775675
  skirt:
    circle: 0.7172116600215152
    darts: true
    flare: 29.1508751584519
    gather: 1.344123897407094
    godet_width: 30.42458099405271
    kind: tiered
    length: 65.27332688531624
    n_godets: 4
    n_gores: 14
    n_tiers: 2
    slit: false
  sleeve:
    cap_angle: 28.887755142850747
    cuff: none
    cuff_length: 6.480814163543588
    end_width: 0.9132785492815905
    length: 0.47215170048857213
    sleeveless: false
  top:
    armhole: cubic
    armhole_depth: 0.11378578308893597
    ease: 3.9950746910620554
    fitted: true
    length: 25.66297016031989
    neck_depth: 2.0013842260513908
    neck_width: 2.2687647421507706
    neckline: crew
    strapless: false
  waistband:
    curved: true
    present: false
    width: 5.367425999359423
