design:
  collar:
    height: 3.8841077870040213
    kind: none
  meta:
    family: dress
  pants:
    cuff: true
    cuff_length: 5.647241421557492
    ease: 6.21990371869546
    hem_width: 0.46602247234811456
    length: 0.937718498801032
  skirt:
    circle: 0.5299178727159635
    darts: true
    flare: 24.89876613805176
    gather: 1.4094988872871286
    godet_width: 14.2945319229174
    kind: pencil
    length: 56.93236497585967
    n_godets: 3
    n_gores: 5
    n_tiers: 2
    slit: false
  sleeve:
    cap_angle: 24.536306486386195
    cuff: band
    cuff_length: 6.481162704056583
    end_width: 0.7339173412609105
    length: 0.24145423284536938
    sleeveless: false
  top:
    armhole: cubic
    armhole_depth: 0.15710437032852095
    ease: 6.880130074164213
    fitted: false
    length: 25.219667966484206
    neck_depth: 14.137549666280014
    neck_width: 3.0017611823018235
    neckline: v
    strapless: false
  waistband:
    curved: true
    present: false
    width: 5.078996976643263
