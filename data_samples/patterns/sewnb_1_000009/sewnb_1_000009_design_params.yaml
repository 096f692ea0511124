design:
  collar:
    height: 3.8999141786953735
    kind: none
  meta:
    family: skirt
  pants:
    cuff: false
    cuff_length: 3.7387839911615512
    ease: 10.15832984906804
    hem_width: 0.4036602250156688
    length: 0.6354367368460776
  skirt:
    circle: 0.5191691493105925
    darts: false
    flare: 23.25170960868582
    gather: 1.3164926306646767
    godet_width: 11.890208818886471
    kind: gores
    length: 44.090703405205254
    n_godets: 4
    n_gores: 7
    n_tiers: 3
    slit: true
  sleeve:
    cap_angle: 19.21067317892797
    cuff: flared
    cuff_length: 7.419711671410551
    end_width: 1.0053657055804208
    length: 0.01585358038366358
    sleeveless: false
  top:
    armhole: cubic
    armhole_depth: 0.2029733046595467
    ease: 8.63149395774282
    fitted: true
    length: 14.153706312784575
    neck_depth: 19.78410668509873
    neck_width: 5.509570607530097
    neckline: boat
    strapless: false
  waistband:
    curved: true
    present: true
    width: 4.636351383412027
