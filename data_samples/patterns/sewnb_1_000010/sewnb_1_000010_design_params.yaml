design:
  collar:
    height: 6.576956953582817
    kind: none
  meta:
    family: skirt
  pants:
    cuff: false
    cuff_length: 3.8770780921830563
    ease: 5.8924341172822094
    hem_width: 0.5122636225573309
    length: 0.4710710251870538
  skirt:
    circle: 0.7209437872344782
    darts: false
    flare: 11.726170743109655
    gather: 1.125414829295512
    godet_width: 23.017336310360754
    kind: godet
    length: 57.637354104145814
    n_godets: 1
    n_gores: 5
    n_tiers: 2
    slit: false
  sleeve:
    cap_angle: 24.88120215812053
    cuff: band
    cuff_length: 7.834941216185865
    end_width: 0.9938376450660868
    length: 0.7453787578815888
    sleeveless: false
  top:
    armhole: cubic
    armhole_depth: 0.4233764474401399
    ease: 8.034522251314744
    fitted: true
    length: 5.148568371120827
    neck_depth: 19.08390492821678
    neck_width: 2.2266154632389425
    neckline: crew
    strapless: false
  waistband:
    curved: false
    present: false
    width: 5.202033458194869
