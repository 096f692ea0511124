design:
  collar:
    height: 6.985440721418415
    kind: none
  meta:
    family: top
  pants:
    cuff: true
    cuff_length: 5.035184947482315
    ease: 10.00248710877931
    hem_width: 0.5535024108539572
    length: 0.41958178451746336
  skirt:
    circle: 0.5055987177307069
    darts: false
    flare: 27.416208549508273
    gather: 1.5028617909174145
    godet_width: 29.305185786189554
    kind: gores
    length: 90.56658201513554
    n_godets: 1
    n_gores: 10
    n_tiers: 3
    slit: false
  sleeve:
    cap_angle: 10.256572171637401
    cuff: band
    cuff_length: 6.1790501813287
    end_width: 0.7603898632222095
    length: 0.5497963041939613
    sleeveless: false
  top:
    armhole: quadratic
    armhole_depth: 0.13136127876578488
    ease: 14.217113681456016
    fitted: true
    length: 26.163086567405628
    neck_depth: 20.485750046918596
    neck_width: 6.096993427114367
    neckline: square
    strapless: false
  waistband:
    curved: true
    present: false
    width: 2.9508763370173607
