design:
  collar:
    height: 6.566944138474066
    kind: band
  meta:
    family: top
  pants:
    cuff: false
    cuff_length: 6.151672713973133
    ease: 2.7861529136985297
    hem_width: 0.6739163572576758
    length: 0.7578133602465467
  skirt:
    circle: 0.4171380584051189
    darts: true
    flare: 9.512792407231675
    gather: 1.456365338479365
    godet_width: 9.957251259478292
    kind: gores
    length: 59.33448895324925
    n_godets: 3
    n_gores: 6
    n_tiers: 2
    slit: true
  sleeve:
    cap_angle: 18.0106156401952
    cuff: none
    cuff_length: 7.704461314331867
    end_width: 1.0756475625332333
    length: 0.2508526792106499
    sleeveless: false
  top:
    armhole: quadratic
    armhole_depth: 0.2883082683535666
    ease: 15.234792954686611
    fitted: true
    length: 23.45040556116611
    neck_depth: 5.637733559760365
    neck_width: 6.160522193565092
    neckline: v
    strapless: false
  waistband:
    curved: true
    present: true
    width: 7.633022803664856
