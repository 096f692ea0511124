design:
  collar:
    height: 6.77898950643344
    kind: none
  meta:
    family: skirt
  pants:
    cuff: true
    cuff_length: 5.960802920566423
    ease: 11.661999881199433
    hem_width: 0.445847686618209
    length: 0.6108927095786301
  skirt:
    circle: 0.7874511109845723
    darts: false
    flare: 20.462155237122044
    gather: 1.1502452292848702
    godet_width: 9.954270712001595
    kind: godet
    length: 50.684729809348454
    n_godets: 2
    n_gores: 10
    n_tiers: 3
    slit: false
  sleeve:
    cap_angle: 17.53599131449333
    cuff: band
    cuff_length: 9.138894976960652
    end_width: 1.0234606875607863
    length: 0.4271448262442865
    sleeveless: false
  top:
    armhole: circle
    armhole_depth: 0.14783078089219512
    ease: 17.689251822304684
    fitted: true
    length: 12.246555144571794
    neck_depth: 8.318089671206007
    neck_width: 4.5611262191699895
    neckline: crew
    strapless: false
  waistband:
    curved: false
    present: true
    width: 7.716050443525731
