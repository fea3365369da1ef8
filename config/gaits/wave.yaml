# The wave gait: one leg at a time, back to front, the left side then the right; five feet
# down at every phase (duty factor 5/6).
name: wave
groups: [[LR], [LM], [LF], [RR], [RM], [RF]]
