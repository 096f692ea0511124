design:
  collar:
    height: 6.827492785659194
    kind: none
  meta:
    family: jumpsuit
  pants:
    cuff: false
    cuff_length: 3.8917994638259934
    ease: 14.026148604628709
    hem_width: 0.4391688135503705
    length: 0.966524686425324
  skirt:
    circle: 0.733178331570981
    darts: false
    flare: 18.36422885662437
    gather: 1.3405847653539165
    godet_width: 30.067743079469725
    kind: gores
    length: 79.80676208085767
    n_godets: 3
    n_gores: 6
    n_tiers: 3
    slit: false
  sleeve:
    cap_angle: 30.285083123643602
    cuff: none
    cuff_length: 10.323103377441472
    end_width: 0.5929141292903698
    length: 0.12534946220581744
    sleeveless: false
  top:
    armhole: circle
    armhole_depth: 0.2952782612199574
    ease: 14.97600852256336
    fitted: false
    length: 17.705042823500442
    neck_depth: 15.239438615265037
    neck_width: 3.6772117071256676
    neckline: scoop
    strapless: false
  waistband:
    curved: false
    present: true
    width: 8.092827025129829
