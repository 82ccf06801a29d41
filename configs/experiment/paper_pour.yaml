# @package _global_
# Tables III-V of the paper: 3 poured objects x 3 receivers, 250 random pouring trials each.
name: paper_pour
studies:
  - task: pour
    variant: pour
    objects: [pringles, white_cup, soft_scrub]
    receivers: [red_cup, red_plate, red_bowl]
