design:
  collar:
    height: 3.7941575712388245
    kind: none
  meta:
    family: top
  pants:
    cuff: true
    cuff_length: 9.638320436920779
    ease: 3.4723266118523908
    hem_width: 0.592057279883898
    length: 0.38868095934911445
  skirt:
    circle: 0.7679415397827205
    darts: true
    flare: 7.490204158706089
    gather: 1.1523305751220172
    godet_width: 25.694343045606516
    kind: straight
    length: 91.75908381454143
    n_godets: 3
    n_gores: 13
    n_tiers: 2
    slit: false
  sleeve:
    cap_angle: 17.503892713580548
    cuff: none
    cuff_length: 5.162293335707172
    end_width: 0.7754033673052348
    length: 0.0778341467188357
    sleeveless: false
  top:
    armhole: cubic
    armhole_depth: 0.3982413619295342
    ease: 15.768747636274252
    fitted: false
    length: 4.727072718173064
    neck_depth: 11.895717245790417
    neck_width: 2.4153619945321547
    neckline: square
    strapless: false
  waistband:
    curved: false
    present: false
    width: 8.415839896915433
