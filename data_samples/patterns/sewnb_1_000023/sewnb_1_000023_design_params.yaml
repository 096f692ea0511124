design:
  collar:
    height: 3.468597752366147
    kind: none
  meta:
    family: skirt
  pants:
    cuff: true
    cuff_length: 6.5212176814968394
    ease: 5.629217891059985
    hem_width: 0.4798461104909511
    length: 0.7756906843292095
  skirt:
    circle: 0.6176145651264372
    darts: true
    flare: 28.98729089301679
    gather: 1.42147106031902
    godet_width: 23.457998047385313
    kind: circle
    length: 45.75863460873103
    n_godets: 2
    n_gores: 9
    n_tiers: 3
    slit: false
  sleeve:
    cap_angle: 24.060491808161768
    cuff: none
    cuff_length: 9.570013358158358
    end_width: 0.8885046427163579
    length: 0.060040875296770824
    sleeveless: false
  top:
    armhole: quadratic
    armhole_depth: 0.3191044196203535
    ease: 11.540582704697979
    fitted: true
    length: 20.497583059222833
    neck_depth: 21.2012925854641
    neck_width: 0.0664211807292856
    neckline: v
    strapless: false
  waistband:
    curved: false
    present: true
    width: 8.008111217229246
