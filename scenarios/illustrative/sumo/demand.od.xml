<?xml version='1.0' encoding='UTF-8'?>
<data>
  <interval id="demand0" begin="0.000" end="3600.000">
    <tazRelation from="1" to="8" count="120" />
    <tazRelation from="1" to="12" count="60" />
    <tazRelation from="9" to="12" count="120" />
    <tazRelation from="9" to="8" count="60" />
  </interval>
  <interval id="demand1" begin="3600.000" end="7200.000">
    <tazRelation from="1" to="8" count="120" />
    <tazRelation from="1" to="12" count="60" />
    <tazRelation from="9" to="12" count="120" />
    <tazRelation from="9" to="8" count="60" />
  </interval>
</data>