# A custom gait, an example of the groups form: a tetrapod, two diagonal legs at a time
# in three groups (duty factor 2/3: four feet down at every phase).
name: tetrapod
groups: [[LF, RR], [LM, RF], [LR, RM]]
