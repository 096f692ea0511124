design:
  collar:
    height: 5.365902790524403
    kind: none
  meta:
    family: skirt
  pants:
    cuff: false
    cuff_length: 8.324930572932784
    ease: 8.290138845948363
    hem_width: 0.3069280897767535
    length: 0.8292755038680302
  skirt:
    circle: 0.6551752430483275
    darts: true
    flare: 18.83090436152529
    gather: 1.4246968204530448
    godet_width: 32.483802886355306
    kind: aline
    length: 88.36147168776009
    n_godets: 2
    n_gores: 8
    n_tiers: 3
    slit: false
  sleeve:
    cap_angle: 19.120699695685115
    cuff: none
    cuff_length: 11.511316451461044
    end_width: 1.009696090377104
    length: 0.24422884364656772
    sleeveless: true
  top:
    armhole: cubic
    armhole_depth: 0.4110586958251652
    ease: 4.546142590019579
    fitted: true
    length: 2.4687138029478373
    neck_depth: 4.744350351763574
    neck_width: 0.5506835332812441
    neckline: square
    strapless: false
  waistband:
    curved: false
    present: true
    width: 6.3370898050207085
