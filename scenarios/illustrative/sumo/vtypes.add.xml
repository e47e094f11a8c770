<?xml version='1.0' encoding='UTF-8'?>
<additional>
  <vType vClass="passenger" speedDev="0.05" sigma="0" color="yellow" id="background" />
  <vType vClass="passenger" speedDev="0" sigma="0" color="red" id="robot" />
</additional>