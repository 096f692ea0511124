design:
  collar:
    height: 5.201184167269963
    kind: none
  meta:
    family: dress
  pants:
    cuff: false
    cuff_length: 4.4591384229887225
    ease: 14.697768569440402
    hem_width: 0.5355979829534007
    length: 0.6404852205478411
  skirt:
    circle: 0.45639105203461916
    darts: true
    flare: 6.126842575222255
    gather: 1.4933498798176141
    godet_width: 31.144070511397192
    kind: aline
    length: 83.37597586385061
    n_godets: 1
    n_gores: 4
    n_tiers: 2
    slit: false
  sleeve:
    cap_angle: 14.381286202679942
    cuff: none
    cuff_length: 7.600316962377685
    end_width: 0.5821627736531789
    length: 0.9006632045440679
    sleeveless: false
  top:
    armhole: quadratic
    armhole_depth: 0.24291792901375087
    ease: 14.816853552451375
    fitted: false
    length: 14.006036915955578
    neck_depth: 14.513553124776841
    neck_width: 0.1700056589214921
    neckline: v
    strapless: false
  waistband:
    curved: false
    present: true
    width: 4.62733169937279
