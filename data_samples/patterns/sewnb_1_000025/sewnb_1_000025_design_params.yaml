design:
  collar:
    height: 5.437750298017301
    kind: none
  meta:
    family: top
  pants:
    cuff: false
    cuff_length: 5.326269710714739
    ease: 14.116441908603758
    hem_width: 0.623031355362154
    length: 0.50649257273228
  skirt:
    circle: 0.89281256075762
    darts: true
    flare: 28.681034638110056
    gather: 1.274700592174868
    godet_width: 34.34407621522464
    kind: gores
    length: 93.88954107863283
    n_godets: 3
    n_gores: 7
    n_tiers: 3
    slit: false
  sleeve:
    cap_angle: 34.22896606739717
    cuff: band
    cuff_length: 10.16999069054534
    end_width: 0.7749212623092832
    length: 0.8095377462506942
    sleeveless: false
  top:
    armhole: cubic
    armhole_depth: 0.19265578010961587
    ease: 7.685294109053017
    fitted: true
    length: 12.809559315653301
    neck_depth: 9.514670910259266
    neck_width: 1.5346708146950951
    neckline: scoop
    strapless: false
  waistband:
    curved: true
    present: true
    width: 2.8865108233037704
