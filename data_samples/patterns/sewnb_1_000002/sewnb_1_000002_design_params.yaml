design:
  collar:
    height: 8.40672356554558
    kind: none
  meta:
    family: top
  pants:
    cuff: false
    cuff_length: 4.201659383637585
    ease: 8.545524351283255
    hem_width: 0.650240013978236
    length: 0.5074371547764546
  skirt:
    circle: 0.7119712189440391
    darts: false
    flare: 19.603081760401697
    gather: 1.23483791122539
    godet_width: 31.607795733039566
    kind: aline
    length: 62.00721986210386
    n_godets: 1
    n_gores: 14
    n_tiers: 2
    slit: false
  sleeve:
    cap_angle: 31.624275284524742
    cuff: none
    cuff_length: 4.4940303117394835
    end_width: 0.7329707603689483
    length: 0.5201158465892175
    sleeveless: false
  top:
    armhole: quadratic
    armhole_depth: 0.17209658291413976
    ease: 9.55998432905946
    fitted: true
    length: 12.064695651241452
    neck_depth: 3.859478820746281
    neck_width: 6.124450609618776
    neckline: crew
    strapless: false
  waistband:
    curved: true
    present: true
    width: 4.517649058965035
