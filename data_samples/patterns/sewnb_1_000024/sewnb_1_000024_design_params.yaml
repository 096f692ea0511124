design:
  collar:
    height: 8.422517276292727
    kind: none
  meta:
    family: dress
  pants:
    cuff: false
    cuff_length: 8.066005079635339
    ease: 5.031087445118263
    hem_width: 0.3251355194882622
    length: 0.774495428775011
  skirt:
    circle: 0.6293945919461036
    darts: true
    flare: 8.2273299445435
    gather: 1.4459656055946772
    godet_width: 26.955226326736884
    kind: straight
    length: 62.20757426815095
    n_godets: 4
    n_gores: 9
    n_tiers: 3
    slit: false
  sleeve:
    cap_angle: 25.240329236193837
    cuff: band
    cuff_length: 11.59560125096017
    end_width: 0.6400729471390727
    length: 0.1121909177595799
    sleeveless: false
  top:
    armhole: quadratic
    armhole_depth: 0.38421785586482815
    ease: 10.897568411025091
    fitted: true
    length: 3.8547572952270843
    neck_depth: 9.709084634272852
    neck_width: 6.378374399265708
    neckline: square
    strapless: true
  waistband:
    curved: false
    present: false
    width: 4.4206575313464045
