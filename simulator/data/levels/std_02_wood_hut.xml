<?xml version="1.0" encoding="utf-16"?>
<!-- Ordinary level: a pig inside a small wooden hut (two posts and a plank); direct shots break in. -->
<!-- won by launch aibirds2014 -30.7, -29.7, -29.4, -28.9, -28.5 to -28.3, -28 to -27.7, -27.2 to -25.5, -25, -24.8 to -24.5, -24.3 to -0.3, -0.1, 0.1 to 0.2, 0.5, 0.8, 1 to 1.1, 1.3 to 1.4, 1.7 to 1.8, 2 to 2.7, 2.9 to 3, 3.2, 5.8 to 9.2, 9.7 to 13.3, 15.9 to 16, 73.9, 76.8 to 76.9, 77.1, 77.4 deg (direct kills at none); sciencebirds -26.8, -26.6, -26.1, -25.8 to -25.7, -25.5 to -25.2, -24.9 to -22.9, -22.4 to -22, -21.8 to -21.7, -21.5 to -20.8, -20.3 to -20.1, -19.9 to 7, 7.2 to 7.4, 7.6 to 11.9, 12.7 to 14.7, 14.9 to 16.2, 19.2, 70.3 to 70.4, 73.2, 73.4, 73.7 to 74.2, 74.4 to 74.6 deg (direct kills at 9.7 to 10.1) (swept -40 to 85 deg in 0.1 deg steps with a red bird under each launch model: cornershot sim simulator/data/levels/std_02_wood_hut.xml --sweep=-40:85 --launch-model aibirds2014|sciencebirds) -->
<Level width="2">
  <Camera x="0" y="2" minWidth="20" maxWidth="30" />
  <Birds>
    <Bird type="BirdRed"/>
    <Bird type="BirdRed"/>
    <Bird type="BirdRed"/>
  </Birds>
  <Slingshot x="-8" y="-2.5" />
  <GameObjects>
    <Block type="RectSmall" material="wood" x="3.3" y="-3.075" rotation="90" />
    <Block type="RectSmall" material="wood" x="4.7" y="-3.075" rotation="90" />
    <Block type="RectMedium" material="wood" x="4" y="-2.54" rotation="0" />
    <Pig type="BasicSmall" material="" x="4" y="-3.265" rotation="0" />
  </GameObjects>
</Level>
