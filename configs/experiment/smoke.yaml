# @package _global_
# A seconds-long check of the whole pipeline: one object per task, a few trials.
name: smoke
trials: 3
studies:
  - task: pick_place
    variant: on_table
    objects: [master_chef_can]
    receivers: []
  - task: pour
    variant: pour
    objects: [pringles]
    receivers: [red_bowl]
output:
  progress: false
