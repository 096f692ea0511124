design:
  collar:
    height: 8.73726619315645
    kind: none
  meta:
    family: dress
  pants:
    cuff: false
    cuff_length: 8.066466085707944
    ease: 12.445687128406739
    hem_width: 0.3595202172025734
    length: 0.8407567961258534
  skirt:
    circle: 0.5433881858676896
    darts: true
    flare: 28.650993971010088
    gather: 1.3220408299636857
    godet_width: 22.761381867961934
    kind: aline
    length: 49.00616343099976
    n_godets: 3
    n_gores: 13
    n_tiers: 2
    slit: true
  sleeve:
    cap_angle: 18.478359578055574
    cuff: flared
    cuff_length: 10.40685512342073
    end_width: 0.5778765128585497
    length: 0.48922226365826926
    sleeveless: false
  top:
    armhole: quadratic
    armhole_depth: 0.17521617730945205
    ease: 10.632567729367457
    fitted: false
    length: 17.801856565105922
    neck_depth: 19.440706634032132
    neck_width: 3.9606956143838916
    neckline: crew
    strapless: false
  waistband:
    curved: true
    present: true
    width: 6.797918147466194
