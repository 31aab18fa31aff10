# Foreground silhouettes (stage `extract`): `video` = background subtraction, `masks` = official masks.
source: video
