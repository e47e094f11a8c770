<?xml version='1.0' encoding='UTF-8'?>
<edges>
  <edge from="1" to="2" numLanes="1" speed="13.883" length="999.600" id="1-2" />
  <edge from="2" to="3" numLanes="1" speed="13.980" length="999.600" id="2-3" />
  <edge from="3" to="14" numLanes="1" speed="13.877" length="666.400" id="3-14" />
  <edge from="14" to="13" numLanes="1" speed="14.019" length="666.400" id="14-13" />
  <edge from="13" to="4" numLanes="1" speed="14.464" length="833.000" id="13-4" />
  <edge from="4" to="8" numLanes="1" speed="13.883" length="1249.500" id="4-8" />
  <edge from="3" to="5" numLanes="1" speed="15.807" length="1249.500" id="3-5" />
  <edge from="5" to="6" numLanes="1" speed="14.350" length="1249.500" id="5-6" />
  <edge from="6" to="7" numLanes="1" speed="14.350" length="1249.500" id="6-7" />
  <edge from="7" to="8" numLanes="1" speed="14.038" length="1249.500" id="7-8" />
  <edge from="13" to="14" numLanes="1" speed="14.462" length="666.400" id="13-14" />
  <edge from="14" to="3" numLanes="1" speed="14.173" length="666.400" id="14-3" />
  <edge from="9" to="10" numLanes="1" speed="13.883" length="833.000" id="9-10" />
  <edge from="10" to="11" numLanes="1" speed="14.350" length="1249.500" id="10-11" />
  <edge from="11" to="12" numLanes="1" speed="13.960" length="1249.500" id="11-12" />
  <edge from="10" to="13" numLanes="1" speed="14.115" length="833.000" id="10-13" />
  <edge from="13" to="11" numLanes="1" speed="14.266" length="999.600" id="13-11" />
</edges>