design:
  collar:
    height: 4.251014281146061
    kind: none
  meta:
    family: top
  pants:
    cuff: true
    cuff_length: 6.690143791497018
    ease: 14.593316992366026
    hem_width: 0.410680742280997
    length: 0.36356377226009606
  skirt:
    circle: 0.9134420083795356
    darts: true
    flare: 21.583589261914675
    gather: 1.5518067028086433
    godet_width: 19.97739824786908
    kind: godet
    length: 54.19119008382909
    n_godets: 3
    n_gores: 8
    n_tiers: 3
    slit: false
  sleeve:
    cap_angle: 23.11625162663866
    cuff: band
    cuff_length: 3.0951565274960124
    end_width: 0.7488988815878458
    length: 0.07325190919045121
    sleeveless: false
  top:
    armhole: quadratic
    armhole_depth: 0.16084487890100285
    ease: 12.109852534435596
    fitted: true
    length: 9.446804980335862
    neck_depth: 15.038910098935077
    neck_width: 3.889878654788485
    neckline: square
    strapless: false
  waistband:
    curved: true
    present: false
    width: 7.522817811848826
