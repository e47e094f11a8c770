<?xml version='1.0' encoding='UTF-8'?>
<tazs>
  <taz id="1">
    <tazSource id="1" weight="1" />
    <tazSink id="1" weight="1" />
  </taz>
  <taz id="8">
    <tazSource id="8" weight="1" />
    <tazSink id="8" weight="1" />
  </taz>
  <taz id="9">
    <tazSource id="9" weight="1" />
    <tazSink id="9" weight="1" />
  </taz>
  <taz id="12">
    <tazSource id="12" weight="1" />
    <tazSink id="12" weight="1" />
  </taz>
</tazs>