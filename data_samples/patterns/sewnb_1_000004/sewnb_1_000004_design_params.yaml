design:
  collar:
    height: 7.894052221923244
    kind: none
  meta:
    family: top
  pants:
    cuff: false
    cuff_length: 8.681994467488167
    ease: 3.5606955932396422
    hem_width: 0.6429926943436737
    length: 0.8958190446154931
  skirt:
    circle: 0.6692110814013332
    darts: true
    flare: 9.637076242501344
    gather: 1.4212434101155882
    godet_width: 21.589475533290155
    kind: circle
    length: 69.80956483535577
    n_godets: 4
    n_gores: 13
    n_tiers: 2
    slit: false
  sleeve:
    cap_angle: 26.944366678849583
    cuff: none
    cuff_length: 7.029194196278295
    end_width: 0.5596544388544434
    length: 0.28617730224938454
    sleeveless: false
  top:
    armhole: cubic
    armhole_depth: 0.17445188850644947
    ease: 18.602476355955172
    fitted: false
    length: 23.8077710584812
    neck_depth: 4.681171825319377
    neck_width: 3.5381804777821846
    neckline: boat
    strapless: false
  waistband:
    curved: true
    present: true
    width: 3.168387303101304
