design:
  collar:
    height: 5.12023441190634
    kind: none
  meta:
    family: top
  pants:
    cuff: true
    cuff_length: 7.364428288762503
    ease: 15.578955785025856
    hem_width: 0.5064274342191515
    length: 0.45442380570383245
  skirt:
    circle: 0.5682452547916239
    darts: true
    flare: 22.510940178901578
    gather: 1.462394970386767
    godet_width: 34.479904394633444
    kind: aline
    length: 44.673500533138714
    n_godets: 2
    n_gores: 9
    n_tiers: 3
    slit: false
  sleeve:
    cap_angle: 14.891951494972766
    cuff: none
    cuff_length: 7.081481005325863
    end_width: 0.9836357868856225
    length: 0.7535131086748066
    sleeveless: false
  top:
    armhole: quadratic
    armhole_depth: 0.10964568963507393
    ease: 4.594873028953407
    fitted: false
    length: 26.612983497126187
    neck_depth: 18.554051876408835
    neck_width: 2.864393954584129
    neckline: v
    strapless: false
  waistband:
    curved: false
    present: false
    width: 6.484521456844763
