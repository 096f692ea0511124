design:
  collar:
    height: 8.969085488490158
    kind: none
  meta:
    family: dress
  pants:
    cuff: false
    cuff_length: 4.637417900560448
    ease: 5.9585938458040735
    hem_width: 0.6599818934595609
    length: 0.941527983334966
  skirt:
    circle: 0.6784209881237278
    darts: true
    flare: 17.507719950897215
    gather: 1.1763286390442786
    godet_width: 19.35262256553853
    kind: circle
    length: 45.098401491928975
    n_godets: 4
    n_gores: 4
    n_tiers: 2
    slit: true
  sleeve:
    cap_angle: 28.866811683632807
    cuff: none
    cuff_length: 6.103517647404076
    end_width: 0.9277389026326938
    length: 0.941571814435908
    sleeveless: false
  top:
    armhole: quadratic
    armhole_depth: 0.3427197161491595
    ease: 9.409825143897983
    fitted: true
    length: 18.588137137555695
    neck_depth: 19.82595028340323
    neck_width: 0.5049892312926944
    neckline: crew
    strapless: false
  waistband:
    curved: false
    present: false
    width: 2.889830862166791
