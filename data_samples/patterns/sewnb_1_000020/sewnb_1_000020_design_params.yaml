design:
  collar:
    height: 4.488885923938833
    kind: none
  meta:
    family: top
  pants:
    cuff: false
    cuff_length: 4.165228651829489
    ease: 12.012011743558414
    hem_width: 0.5094138425074791
    length: 0.4784085186266783
  skirt:
    circle: 0.9082051559590316
    darts: false
    flare: 16.099074571449666
    gather: 1.2587056968642891
    godet_width: 30.555553453278
    kind: aline
    length: 91.0201421471818
    n_godets: 2
    n_gores: 10
    n_tiers: 3
    slit: false
  sleeve:
    cap_angle: 9.601677463219925
    cuff: none
    cuff_length: 9.097377854938113
    end_width: 0.5766032607380694
    length: 0.2354675673477432
    sleeveless: false
  top:
    armhole: cubic
    armhole_depth: 0.1702006013945401
    ease: 15.895228009983102
    fitted: false
    length: 6.256232597381733
    neck_depth: 5.8891431781581565
    neck_width: 3.1490947093034003
    neckline: v
    strapless: false
  waistband:
    curved: false
    present: true
    width: 7.895595926771692
