design:
  collar:
    height: 4.835520770740905
    kind: none
  meta:
    family: dress
  pants:
    cuff: false
    cuff_length: 6.812734344534059
    ease: 2.195936422065251
    hem_width: 0.5759831450970694
    length: 0.48858591200200874
  skirt:
    circle: 0.7216336975426885
    darts: false
    flare: 4.032852039967043
    gather: 1.31726615041816
    godet_width: 16.213947964559456
    kind: godet
    length: 27.576727789575685
    n_godets: 3
    n_gores: 10
    n_tiers: 3
    slit: false
  sleeve:
    cap_angle: 21.028285283053716
    cuff: none
    cuff_length: 6.949749516310691
    end_width: 0.8354494242143607
    length: 0.8124022829499741
    sleeveless: false
  top:
    armhole: quadratic
    armhole_depth: 0.316069925008439
    ease: 7.2196546763553595
    fitted: false
    length: 15.37985006607881
    neck_depth: 19.339398236130176
    neck_width: 0.6935764906104381
    neckline: v
    strapless: false
  waistband:
    curved: false
    present: true
    width: 8.942307376346431
