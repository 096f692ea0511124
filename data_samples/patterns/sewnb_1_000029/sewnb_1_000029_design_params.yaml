design:
  collar:
    height: 8.881933623959526
    kind: none
  meta:
    family: pants
  pants:
    cuff: false
    cuff_length: 8.253922575684147
    ease: 2.153075049195696
    hem_width: 0.5972788277213912
    length: 0.6478235266922958
  skirt:
    circle: 0.8820902063155223
    darts: false
    flare: 0.722860227128097
    gather: 1.5385656439542434
    godet_width: 33.487729745462616
    kind: circle
    length: 37.469303066464576
    n_godets: 2
    n_gores: 6
    n_tiers: 2
    slit: true
  sleeve:
    cap_angle: 34.79953720541456
    cuff: band
    cuff_length: 4.171712962132526
    end_width: 0.9724031015904522
    length: 0.6627587669953408
    sleeveless: false
  top:
    armhole: circle
    armhole_depth: 0.2990556907135972
    ease: 8.609011928907506
    fitted: true
    length: 0.09714598092299997
    neck_depth: 14.244074297753112
    neck_width: 4.251423907084805
    neckline: crew
    strapless: false
  waistband:
    curved: true
    present: true
    width: 3.2629976328739025
