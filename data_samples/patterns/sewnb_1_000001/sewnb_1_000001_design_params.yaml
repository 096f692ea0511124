design:
  collar:
    height: 8.120388878675607
    kind: band
  meta:
    family: dress
  pants:
    cuff: false
    cuff_length: 5.398329200531287
    ease: 14.97187015098219
    hem_width: 0.4460553755689947
    length: 0.6546226875877423
  skirt:
    circle: 0.4137328217719128
    darts: true
    flare: 9.192743739857601
    gather: 1.4546846195769636
    godet_width: 11.176489472842473
    kind: tiered
    length: 58.6553233898166
    n_godets: 4
    n_gores: 14
    n_tiers: 3
    slit: true
  sleeve:
    cap_angle: 11.325354579564497
    cuff: none
    cuff_length: 3.0481659066754276
    end_width: 0.7115972374814946
    length: 0.2849323562728311
    sleeveless: false
  top:
    armhole: circle
    armhole_depth: 0.38505120066092324
    ease: 11.137387878063498
    fitted: true
    length: 17.133087262078444
    neck_depth: 3.534056578680709
    neck_width: 3.0618644456794324
    neckline: crew
    strapless: false
  waistband:
    curved: true
    present: true
    width: 4.645038112389452
