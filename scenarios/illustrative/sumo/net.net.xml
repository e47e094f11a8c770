<?xml version="1.0" encoding="UTF-8"?>

<!-- generated on 2026-12-15T11:22:18.222241+00:00 by Eclipse SUMO netconvert 1.28.0
<netconvertConfiguration xmlns:xsi="http://www.w3.org/2001/XMLSchema-instance" xsi:noNamespaceSchemaLocation="http://sumo.dlr.de/xsd/netconvertConfiguration.xsd">

    <input>
        <node-files value="plain/net.nod.xml"/>
        <edge-files value="plain/net.edg.xml"/>
        <connection-files value="plain/zones.con.xml"/>
    </input>

    <output>
        <output-file value="net.net.xml"/>
    </output>

    <tls_building>
        <tls.guess value="true"/>
    </tls_building>

    <junctions>
        <no-turnarounds.geometry value="false"/>
    </junctions>

    <report>
        <no-warnings value="true"/>
    </report>

</netconvertConfiguration>
-->

<net version="1.20" junctionCornerDetail="5" limitTurnSpeed="5.50" xmlns:xsi="http://www.w3.org/2001/XMLSchema-instance" xsi:noNamespaceSchemaLocation="http://sumo.dlr.de/xsd/net_file.xsd">

    <location netOffset="0.00,1599.36" convBoundary="0.00,0.00,5412.83,2898.84" origBoundary="0.00,-1599.36,5412.83,1299.48" projParameter="!"/>

    <edge id=":10_0" function="internal">
        <lane id=":10_0_0" index="0" speed="14.00" length="6.03" shape="2896.68,2348.66 2898.01,2347.51 2898.71,2346.52 2899.23,2345.36 2900.05,2343.76"/>
    </edge>
    <edge id=":10_1" function="internal">
        <lane id=":10_1_0" index="0" speed="9.51" length="5.80" shape="2896.68,2348.66 2898.11,2347.77 2899.23,2347.43 2900.46,2347.41 2902.18,2347.46"/>
    </edge>
    <edge id=":11_0" function="internal">
        <lane id=":11_0_0" index="0" speed="9.65" length="7.75" shape="4144.78,2343.63 4146.41,2345.29 4147.60,2346.48 4148.97,2347.21 4151.14,2347.46"/>
    </edge>
    <edge id=":11_1" function="internal">
        <lane id=":11_1_0" index="0" speed="14.16" length="7.85" shape="4143.29,2347.46 4151.14,2347.46"/>
    </edge>
    <edge id=":13_0" function="internal">
        <lane id=":13_0_0" index="0" speed="14.24" length="18.27" shape="3321.13,1597.76 3339.41,1597.76"/>
    </edge>
    <edge id=":13_1" function="internal">
        <lane id=":13_1_0" index="0" speed="14.14" length="17.33" shape="3321.13,1597.76 3325.25,1598.14 3329.70,1599.23 3333.90,1600.96 3337.27,1603.24"/>
    </edge>
    <edge id=":13_2" function="internal">
        <lane id=":13_2_0" index="0" speed="3.65" length="1.44" shape="3321.13,1597.76 3322.33,1598.56"/>
    </edge>
    <edge id=":13_6" function="internal">
        <lane id=":13_6_0" index="0" speed="3.65" length="3.23" shape="3322.33,1598.56 3322.73,1599.36 3322.33,1600.16 3321.13,1600.96"/>
    </edge>
    <edge id=":13_3" function="internal">
        <lane id=":13_3_0" index="0" speed="5.67" length="9.24" shape="3324.52,1606.82 3325.58,1604.26 3325.37,1602.43 3323.88,1601.33 3321.13,1600.96"/>
    </edge>
    <edge id=":13_4" function="internal">
        <lane id=":13_4_0" index="0" speed="11.50" length="7.54" shape="3324.52,1606.82 3327.41,1602.86 3329.45,1601.19"/>
    </edge>
    <edge id=":13_5" function="internal">
        <lane id=":13_5_0" index="0" speed="7.86" length="7.84" shape="3324.52,1606.82 3327.48,1602.85 3329.93,1601.34"/>
    </edge>
    <edge id=":13_7" function="internal">
        <lane id=":13_7_0" index="0" speed="11.50" length="10.76" shape="3329.45,1601.19 3330.85,1600.03 3334.85,1598.33 3339.41,1597.76"/>
    </edge>
    <edge id=":13_8" function="internal">
        <lane id=":13_8_0" index="0" speed="7.86" length="8.09" shape="3329.93,1601.34 3330.59,1600.93 3333.85,1601.06 3337.27,1603.24"/>
    </edge>
    <edge id=":14_0" function="internal">
        <lane id=":14_0_0" index="0" speed="14.32" length="0.10" shape="2664.93,1600.96 2664.93,1600.96"/>
    </edge>
    <edge id=":14_1" function="internal">
        <lane id=":14_1_0" index="0" speed="3.65" length="2.34" shape="2664.93,1600.96 2663.73,1600.16 2663.33,1599.36"/>
    </edge>
    <edge id=":14_4" function="internal">
        <lane id=":14_4_0" index="0" speed="3.65" length="2.34" shape="2663.33,1599.36 2663.73,1598.56 2664.93,1597.76"/>
    </edge>
    <edge id=":14_2" function="internal">
        <lane id=":14_2_0" index="0" speed="13.95" length="0.10" shape="2664.93,1597.76 2664.93,1597.76"/>
    </edge>
    <edge id=":14_3" function="internal">
        <lane id=":14_3_0" index="0" speed="3.65" length="2.34" shape="2664.93,1597.76 2666.13,1598.56 2666.53,1599.36"/>
    </edge>
    <edge id=":14_5" function="internal">
        <lane id=":14_5_0" index="0" speed="3.65" length="2.34" shape="2666.53,1599.36 2666.13,1600.16 2664.93,1600.96"/>
    </edge>
    <edge id=":2_0" function="internal">
        <lane id=":2_0_0" index="0" speed="13.93" length="0.10" shape="999.60,1597.76 999.60,1597.76"/>
    </edge>
    <edge id=":3_0" function="internal">
        <lane id=":3_0_0" index="0" speed="6.25" length="2.64" shape="2003.20,1600.96 2000.61,1600.47"/>
    </edge>
    <edge id=":3_1" function="internal">
        <lane id=":3_1_0" index="0" speed="3.65" length="1.44" shape="2003.20,1600.96 2002.00,1600.16"/>
    </edge>
    <edge id=":3_4" function="internal">
        <lane id=":3_4_0" index="0" speed="6.25" length="8.09" shape="2000.61,1600.47 1999.22,1598.99 1999.05,1596.53 2000.08,1593.08"/>
    </edge>
    <edge id=":3_5" function="internal">
        <lane id=":3_5_0" index="0" speed="3.65" length="3.23" shape="2002.00,1600.16 2001.60,1599.36 2002.00,1598.56 2003.20,1597.76"/>
    </edge>
    <edge id=":3_2" function="internal">
        <lane id=":3_2_0" index="0" speed="7.17" length="7.82" shape="1994.40,1597.76 1996.16,1597.47 1997.69,1596.59 1999.00,1595.13 2000.08,1593.08"/>
    </edge>
    <edge id=":3_3" function="internal">
        <lane id=":3_3_0" index="0" speed="13.93" length="8.80" shape="1994.40,1597.76 2003.20,1597.76"/>
    </edge>
    <edge id=":4_0" function="internal">
        <lane id=":4_0_0" index="0" speed="14.17" length="0.10" shape="4163.33,1597.76 4163.33,1597.76"/>
    </edge>
    <edge id=":5_0" function="internal">
        <lane id=":5_0_0" index="0" speed="4.19" length="1.27" shape="2497.52,399.22 2497.68,398.94 2497.87,398.70 2498.12,398.50 2498.41,398.35"/>
    </edge>
    <edge id=":6_0" function="internal">
        <lane id=":6_0_0" index="0" speed="4.28" length="1.19" shape="3498.01,-1.49 3498.33,-1.61 3498.57,-1.65 3498.82,-1.61 3499.15,-1.50"/>
    </edge>
    <edge id=":7_0" function="internal">
        <lane id=":7_0_0" index="0" speed="4.44" length="1.01" shape="4598.71,398.34 4598.98,398.44 4599.16,398.55 4599.31,398.70 4599.48,398.94"/>
    </edge>

    <edge id="1-2" from="1" to="2" priority="-1" length="999.60">
        <lane id="1-2_0" index="0" speed="13.88" length="999.60" shape="0.00,1597.76 999.60,1597.76"/>
    </edge>
    <edge id="10-11" from="10" to="11" priority="-1" length="1249.50">
        <lane id="10-11_0" index="0" speed="14.35" length="1249.50" shape="2902.18,2347.46 4143.29,2347.46"/>
    </edge>
    <edge id="10-13" from="10" to="13" priority="-1" length="833.00">
        <lane id="10-13_0" index="0" speed="14.12" length="833.00" shape="2900.05,2343.76 3324.52,1606.82"/>
    </edge>
    <edge id="11-12" from="11" to="12" priority="-1" length="1249.50">
        <lane id="11-12_0" index="0" speed="13.96" length="1249.50" shape="4151.14,2347.46 5397.84,2347.46"/>
    </edge>
    <edge id="13-11" from="13" to="11" priority="-1" length="999.60">
        <lane id="13-11_0" index="0" speed="14.27" length="999.60" shape="3337.27,1603.24 4144.78,2343.63"/>
    </edge>
    <edge id="13-14" from="13" to="14" priority="-1" length="666.40">
        <lane id="13-14_0" index="0" speed="14.46" length="666.40" shape="3321.13,1600.96 2664.93,1600.96"/>
    </edge>
    <edge id="13-4" from="13" to="4" priority="-1" length="833.00">
        <lane id="13-4_0" index="0" speed="14.46" length="833.00" shape="3339.41,1597.76 4163.33,1597.76"/>
    </edge>
    <edge id="14-13" from="14" to="13" priority="-1" length="666.40">
        <lane id="14-13_0" index="0" speed="14.02" length="666.40" shape="2664.93,1597.76 3321.13,1597.76"/>
    </edge>
    <edge id="14-3" from="14" to="3" priority="-1" length="666.40">
        <lane id="14-3_0" index="0" speed="14.17" length="666.40" shape="2664.93,1600.96 2003.20,1600.96"/>
    </edge>
    <edge id="2-3" from="2" to="3" priority="-1" length="999.60">
        <lane id="2-3_0" index="0" speed="13.98" length="999.60" shape="999.60,1597.76 1994.40,1597.76"/>
    </edge>
    <edge id="3-14" from="3" to="14" priority="-1" length="666.40">
        <lane id="3-14_0" index="0" speed="13.88" length="666.40" shape="2003.20,1597.76 2664.93,1597.76"/>
    </edge>
    <edge id="3-5" from="3" to="5" priority="-1" length="1249.50">
        <lane id="3-5_0" index="0" speed="15.81" length="1249.50" shape="2000.08,1593.08 2497.52,399.22"/>
    </edge>
    <edge id="4-8" from="4" to="8" priority="-1" length="1249.50">
        <lane id="4-8_0" index="0" speed="13.88" length="1249.50" shape="4163.33,1597.76 5409.16,1597.76"/>
    </edge>
    <edge id="5-6" from="5" to="6" priority="-1" length="1249.50">
        <lane id="5-6_0" index="0" speed="14.35" length="1249.50" shape="2498.41,398.35 3498.01,-1.49"/>
    </edge>
    <edge id="6-7" from="6" to="7" priority="-1" length="1249.50">
        <lane id="6-7_0" index="0" speed="14.35" length="1249.50" shape="3499.15,-1.50 4598.71,398.34"/>
    </edge>
    <edge id="7-8" from="7" to="8" priority="-1" length="1249.50">
        <lane id="7-8_0" index="0" speed="14.04" length="1249.50" shape="4599.48,398.94 5411.14,1594.02"/>
    </edge>
    <edge id="9-10" from="9" to="10" priority="-1" length="833.00">
        <lane id="9-10_0" index="0" speed="13.88" length="833.00" shape="2148.19,2897.55 2896.68,2348.66"/>
    </edge>

    <junction id="1" type="dead_end" x="0.00" y="1599.36" incLanes="" intLanes="" shape="0.00,1599.36 0.00,1596.16"/>
    <junction id="10" type="priority" x="2898.84" y="2349.06" incLanes="9-10_0" intLanes=":10_0_0 :10_1_0" shape="2902.18,2349.06 2902.18,2345.86 2901.43,2345.72 2901.25,2345.54 2901.18,2345.28 2901.24,2344.96 2901.43,2344.56 2898.66,2342.96 2897.79,2344.77 2897.50,2345.44 2897.15,2346.04 2896.60,2346.66 2895.74,2347.37 2897.63,2349.95 2899.13,2349.11 2899.74,2348.99 2900.39,2348.99 2901.17,2349.03">
        <request index="0" response="00" foes="00" cont="0"/>
        <request index="1" response="00" foes="00" cont="0"/>
    </junction>
    <junction id="11" type="priority" x="4148.34" y="2349.06" incLanes="13-11_0 10-11_0" intLanes=":11_0_0 :11_1_0" shape="4151.14,2349.06 4151.14,2345.86 4148.89,2345.45 4148.19,2344.95 4147.56,2344.28 4146.84,2343.44 4145.87,2342.45 4143.70,2344.81 4144.17,2345.39 4144.17,2345.60 4144.03,2345.74 4143.74,2345.83 4143.29,2345.86 4143.29,2349.06">
        <request index="0" response="00" foes="10" cont="0"/>
        <request index="1" response="01" foes="01" cont="0"/>
    </junction>
    <junction id="12" type="dead_end" x="5397.84" y="2349.06" incLanes="11-12_0" intLanes="" shape="5397.84,2345.86 5397.84,2349.06"/>
    <junction id="13" type="priority" x="3330.67" y="1599.36" incLanes="14-13_0 10-13_0" intLanes=":13_0_0 :13_1_0 :13_6_0 :13_3_0 :13_7_0 :13_8_0" shape="3336.19,1604.42 3338.35,1602.06 3337.16,1600.56 3337.14,1600.04 3337.51,1599.66 3338.26,1599.44 3339.41,1599.36 3339.41,1596.16 3321.13,1596.16 3321.13,1602.56 3323.13,1602.95 3323.63,1603.43 3323.80,1604.10 3323.64,1604.97 3323.14,1606.03 3325.91,1607.62 3327.52,1605.24 3329.17,1603.60 3330.86,1602.69 3332.59,1602.53 3334.37,1603.10">
        <request index="0" response="000000" foes="010000" cont="0"/>
        <request index="1" response="000000" foes="110000" cont="0"/>
        <request index="2" response="001000" foes="001000" cont="1"/>
        <request index="3" response="000000" foes="000100" cont="0"/>
        <request index="4" response="000011" foes="000011" cont="1"/>
        <request index="5" response="000010" foes="000010" cont="1"/>
    </junction>
    <junction id="14" type="priority" x="2664.93" y="1599.36" incLanes="13-14_0 3-14_0" intLanes=":14_0_0 :14_4_0 :14_2_0 :14_5_0" shape="2664.93,1602.56 2664.93,1596.16 2664.93,1602.56">
        <request index="0" response="0000" foes="1000" cont="0"/>
        <request index="1" response="0100" foes="0100" cont="1"/>
        <request index="2" response="0000" foes="0010" cont="0"/>
        <request index="3" response="0001" foes="0001" cont="1"/>
    </junction>
    <junction id="2" type="priority" x="999.60" y="1599.36" incLanes="1-2_0" intLanes=":2_0_0" shape="999.60,1599.36 999.60,1596.16 999.60,1599.36">
        <request index="0" response="0" foes="0" cont="0"/>
    </junction>
    <junction id="3" type="priority" x="1999.20" y="1599.36" incLanes="14-3_0 2-3_0" intLanes=":3_4_0 :3_5_0 :3_2_0 :3_3_0" shape="2003.20,1602.56 2003.20,1596.16 2001.83,1595.89 2001.46,1595.54 2001.29,1595.07 2001.32,1594.45 2001.56,1593.70 1998.61,1592.47 1997.45,1594.52 1996.78,1595.24 1996.05,1595.75 1995.26,1596.06 1994.40,1596.16 1994.40,1599.36 1997.72,1600.19 1999.88,1601.73 2001.25,1602.32">
        <request index="0" response="1100" foes="1100" cont="1"/>
        <request index="1" response="1000" foes="1000" cont="1"/>
        <request index="2" response="0000" foes="0001" cont="0"/>
        <request index="3" response="0000" foes="0011" cont="0"/>
    </junction>
    <junction id="4" type="priority" x="4163.33" y="1599.36" incLanes="13-4_0" intLanes=":4_0_0" shape="4163.33,1599.36 4163.33,1596.16 4163.33,1599.36">
        <request index="0" response="0" foes="0" cont="0"/>
    </junction>
    <junction id="5" type="priority" x="2499.00" y="399.84" incLanes="3-5_0" intLanes=":5_0_0" shape="2499.00,399.84 2497.81,396.87 2497.06,397.28 2496.75,397.55 2496.47,397.86 2496.24,398.22 2496.05,398.61">
        <request index="0" response="0" foes="0" cont="0"/>
    </junction>
    <junction id="6" type="priority" x="3498.60" y="0.00" incLanes="5-6_0" intLanes=":6_0_0" shape="3498.60,-0.00 3499.69,-3.01 3498.86,-3.27 3498.55,-3.29 3498.24,-3.26 3497.87,-3.15 3497.41,-2.97">
        <request index="0" response="0" foes="0" cont="0"/>
    </junction>
    <junction id="7" type="priority" x="4598.16" y="399.84" incLanes="6-7_0" intLanes=":7_0_0" shape="4598.16,399.84 4600.81,398.04 4600.36,397.44 4600.17,397.26 4599.94,397.11 4599.65,396.98 4599.25,396.83">
        <request index="0" response="0" foes="0" cont="0"/>
    </junction>
    <junction id="8" type="dead_end" x="5412.83" y="1599.36" incLanes="7-8_0 4-8_0" intLanes="" shape="5412.46,1593.12 5409.81,1594.92 5410.12,1595.61 5410.07,1595.85 5409.90,1596.02 5409.59,1596.13 5409.16,1596.16 5409.16,1599.36 5411.34,1599.19 5412.88,1598.67 5413.75,1597.80 5413.98,1596.59 5413.55,1595.03"/>
    <junction id="9" type="dead_end" x="2149.14" y="2898.84" incLanes="" intLanes="" shape="2149.14,2898.84 2147.25,2896.26"/>

    <junction id=":13_6_0" type="internal" x="3322.33" y="1598.56" incLanes=":13_2_0 10-13_0" intLanes=":13_3_0"/>
    <junction id=":13_7_0" type="internal" x="3329.45" y="1601.19" incLanes=":13_4_0 14-13_0" intLanes=":13_0_0 :13_1_0"/>
    <junction id=":13_8_0" type="internal" x="3329.93" y="1601.34" incLanes=":13_5_0 14-13_0" intLanes=":13_1_0"/>
    <junction id=":14_4_0" type="internal" x="2663.33" y="1599.36" incLanes=":14_1_0 3-14_0" intLanes=":14_2_0"/>
    <junction id=":14_5_0" type="internal" x="2666.53" y="1599.36" incLanes=":14_3_0 13-14_0" intLanes=":14_0_0"/>
    <junction id=":3_4_0" type="internal" x="2000.61" y="1600.47" incLanes=":3_0_0 2-3_0" intLanes=":3_2_0 :3_3_0"/>
    <junction id=":3_5_0" type="internal" x="2002.00" y="1600.16" incLanes=":3_1_0 2-3_0" intLanes=":3_3_0"/>

    <connection from="1-2" to="2-3" fromLane="0" toLane="0" via=":2_0_0" dir="s" state="M"/>
    <connection from="10-11" to="11-12" fromLane="0" toLane="0" via=":11_1_0" dir="s" state="m"/>
    <connection from="10-13" to="13-14" fromLane="0" toLane="0" via=":13_3_0" dir="r" state="M"/>
    <connection from="10-13" to="13-4" fromLane="0" toLane="0" via=":13_4_0" dir="L" state="m"/>
    <connection from="10-13" to="13-11" fromLane="0" toLane="0" via=":13_5_0" dir="l" state="m"/>
    <connection from="13-11" to="11-12" fromLane="0" toLane="0" via=":11_0_0" dir="s" state="M"/>
    <connection from="13-14" to="14-3" fromLane="0" toLane="0" keepClear="0" via=":14_0_0" dir="s" state="M"/>
    <connection from="13-14" to="14-13" fromLane="0" toLane="0" via=":14_1_0" dir="t" state="m"/>
    <connection from="13-4" to="4-8" fromLane="0" toLane="0" via=":4_0_0" dir="s" state="M"/>
    <connection from="14-13" to="13-4" fromLane="0" toLane="0" via=":13_0_0" dir="s" state="M"/>
    <connection from="14-13" to="13-11" fromLane="0" toLane="0" via=":13_1_0" dir="L" state="M"/>
    <connection from="14-13" to="13-14" fromLane="0" toLane="0" via=":13_2_0" dir="t" state="m"/>
    <connection from="14-3" to="3-5" fromLane="0" toLane="0" via=":3_0_0" dir="l" state="m"/>
    <connection from="14-3" to="3-14" fromLane="0" toLane="0" via=":3_1_0" dir="t" state="m"/>
    <connection from="2-3" to="3-5" fromLane="0" toLane="0" via=":3_2_0" dir="r" state="M"/>
    <connection from="2-3" to="3-14" fromLane="0" toLane="0" via=":3_3_0" dir="s" state="M"/>
    <connection from="3-14" to="14-13" fromLane="0" toLane="0" keepClear="0" via=":14_2_0" dir="s" state="M"/>
    <connection from="3-14" to="14-3" fromLane="0" toLane="0" via=":14_3_0" dir="t" state="m"/>
    <connection from="3-5" to="5-6" fromLane="0" toLane="0" via=":5_0_0" dir="l" state="M"/>
    <connection from="5-6" to="6-7" fromLane="0" toLane="0" via=":6_0_0" dir="s" state="M"/>
    <connection from="6-7" to="7-8" fromLane="0" toLane="0" via=":7_0_0" dir="s" state="M"/>
    <connection from="9-10" to="10-13" fromLane="0" toLane="0" via=":10_0_0" dir="s" state="M"/>
    <connection from="9-10" to="10-11" fromLane="0" toLane="0" via=":10_1_0" dir="L" state="M"/>

    <connection from=":10_0" to="10-13" fromLane="0" toLane="0" dir="s" state="M"/>
    <connection from=":10_1" to="10-11" fromLane="0" toLane="0" dir="L" state="M"/>
    <connection from=":11_0" to="11-12" fromLane="0" toLane="0" dir="s" state="M"/>
    <connection from=":11_1" to="11-12" fromLane="0" toLane="0" dir="s" state="M"/>
    <connection from=":13_0" to="13-4" fromLane="0" toLane="0" dir="s" state="M"/>
    <connection from=":13_1" to="13-11" fromLane="0" toLane="0" dir="L" state="M"/>
    <connection from=":13_2" to="13-14" fromLane="0" toLane="0" via=":13_6_0" dir="t" state="m"/>
    <connection from=":13_6" to="13-14" fromLane="0" toLane="0" dir="t" state="M"/>
    <connection from=":13_3" to="13-14" fromLane="0" toLane="0" dir="r" state="M"/>
    <connection from=":13_4" to="13-4" fromLane="0" toLane="0" via=":13_7_0" dir="L" state="m"/>
    <connection from=":13_7" to="13-4" fromLane="0" toLane="0" dir="L" state="M"/>
    <connection from=":13_5" to="13-11" fromLane="0" toLane="0" via=":13_8_0" dir="l" state="m"/>
    <connection from=":13_8" to="13-11" fromLane="0" toLane="0" dir="l" state="M"/>
    <connection from=":14_0" to="14-3" fromLane="0" toLane="0" dir="s" state="M"/>
    <connection from=":14_1" to="14-13" fromLane="0" toLane="0" via=":14_4_0" dir="t" state="m"/>
    <connection from=":14_4" to="14-13" fromLane="0" toLane="0" dir="t" state="M"/>
    <connection from=":14_2" to="14-13" fromLane="0" toLane="0" dir="s" state="M"/>
    <connection from=":14_3" to="14-3" fromLane="0" toLane="0" via=":14_5_0" dir="t" state="m"/>
    <connection from=":14_5" to="14-3" fromLane="0" toLane="0" dir="t" state="M"/>
    <connection from=":2_0" to="2-3" fromLane="0" toLane="0" dir="s" state="M"/>
    <connection from=":3_0" to="3-5" fromLane="0" toLane="0" via=":3_4_0" dir="l" state="m"/>
    <connection from=":3_4" to="3-5" fromLane="0" toLane="0" dir="l" state="M"/>
    <connection from=":3_1" to="3-14" fromLane="0" toLane="0" via=":3_5_0" dir="t" state="m"/>
    <connection from=":3_5" to="3-14" fromLane="0" toLane="0" dir="t" state="M"/>
    <connection from=":3_2" to="3-5" fromLane="0" toLane="0" dir="r" state="M"/>
    <connection from=":3_3" to="3-14" fromLane="0" toLane="0" dir="s" state="M"/>
    <connection from=":4_0" to="4-8" fromLane="0" toLane="0" dir="s" state="M"/>
    <connection from=":5_0" to="5-6" fromLane="0" toLane="0" dir="l" state="M"/>
    <connection from=":6_0" to="6-7" fromLane="0" toLane="0" dir="s" state="M"/>
    <connection from=":7_0" to="7-8" fromLane="0" toLane="0" dir="s" state="M"/>

</net>
