# Chapter 2 model verification (Tables 2.3, 2.5, 2.6; figures 2.10-2.13): the robot of
# Table 2.2 alone; `adeptsim modal` takes the points, tool mass and load as options.
name: ch2
payload: 0.0
