<?xml version='1.0' encoding='UTF-8'?>
<!-- gear_hil: fuselage accelerations, struts (travel, valve command, force), runway, timing.
     PlotJuggler 3: File > Load layout, then load a recording (DataLoad MCAP) or start the
     "ROS2 Topic Subscriber". docs/analysis.md, "Looking at a run". -->
<root>
 <tabbed_widget name="Main Window" parent="main_window">
  <Tab containers="1" tab_name="fuselage">
   <Container>
    <DockSplitter orientation="-" sizes="0.333333;0.333333;0.333333" count="3">
     <DockArea name="bounce acceleration (m/s^2)">
      <plot style="Lines" mode="TimeSeries" flip_x="false" flip_y="false">
       <range left="0.000000" right="1.000000" top="1.000000" bottom="0.000000"/>
       <limitY/>
       <curve name="/airframe/accel/accel/linear/z" color="#1f77b4"/>
      </plot>
     </DockArea>
     <DockArea name="pitch acceleration (rad/s^2)">
      <plot style="Lines" mode="TimeSeries" flip_x="false" flip_y="false">
       <range left="0.000000" right="1.000000" top="1.000000" bottom="0.000000"/>
       <limitY/>
       <curve name="/airframe/accel/accel/angular/y" color="#1f77b4"/>
      </plot>
     </DockArea>
     <DockArea name="roll acceleration (rad/s^2)">
      <plot style="Lines" mode="TimeSeries" flip_x="false" flip_y="false">
       <range left="0.000000" right="1.000000" top="1.000000" bottom="0.000000"/>
       <limitY/>
       <curve name="/airframe/accel/accel/angular/x" color="#1f77b4"/>
      </plot>
     </DockArea>
    </DockSplitter>
   </Container>
  </Tab>
  <Tab containers="1" tab_name="struts">
   <Container>
    <DockSplitter orientation="|" sizes="0.333333;0.333333;0.333333" count="3">
     <DockSplitter orientation="-" sizes="0.333333;0.333333;0.333333" count="3">
      <DockArea name="nose: strut travel (m)">
       <plot style="Lines" mode="TimeSeries" flip_x="false" flip_y="false">
        <range left="0.000000" right="1.000000" top="1.000000" bottom="0.000000"/>
        <limitY/>
        <curve name="/gear/nose/strut/nose/position" color="#1f77b4"/>
       </plot>
      </DockArea>
      <DockArea name="nose: valve command (m)">
       <plot style="Lines" mode="TimeSeries" flip_x="false" flip_y="false">
        <range left="0.000000" right="1.000000" top="1.000000" bottom="0.000000"/>
        <limitY/>
        <curve name="/gear/nose/valve_cmd/nose/position" color="#1f77b4"/>
       </plot>
      </DockArea>
      <DockArea name="nose: active force (N)">
       <plot style="Lines" mode="TimeSeries" flip_x="false" flip_y="false">
        <range left="0.000000" right="1.000000" top="1.000000" bottom="0.000000"/>
        <limitY/>
        <curve name="/gear/nose/strut/nose/effort" color="#1f77b4"/>
       </plot>
      </DockArea>
     </DockSplitter>
     <DockSplitter orientation="-" sizes="0.333333;0.333333;0.333333" count="3">
      <DockArea name="left_main: strut travel (m)">
       <plot style="Lines" mode="TimeSeries" flip_x="false" flip_y="false">
        <range left="0.000000" right="1.000000" top="1.000000" bottom="0.000000"/>
        <limitY/>
        <curve name="/gear/left_main/strut/left_main/position" color="#1f77b4"/>
       </plot>
      </DockArea>
      <DockArea name="left_main: valve command (m)">
       <plot style="Lines" mode="TimeSeries" flip_x="false" flip_y="false">
        <range left="0.000000" right="1.000000" top="1.000000" bottom="0.000000"/>
        <limitY/>
        <curve name="/gear/left_main/valve_cmd/left_main/position" color="#1f77b4"/>
       </plot>
      </DockArea>
      <DockArea name="left_main: active force (N)">
       <plot style="Lines" mode="TimeSeries" flip_x="false" flip_y="false">
        <range left="0.000000" right="1.000000" top="1.000000" bottom="0.000000"/>
        <limitY/>
        <curve name="/gear/left_main/strut/left_main/effort" color="#1f77b4"/>
       </plot>
      </DockArea>
     </DockSplitter>
     <DockSplitter orientation="-" sizes="0.333333;0.333333;0.333333" count="3">
      <DockArea name="right_main: strut travel (m)">
       <plot style="Lines" mode="TimeSeries" flip_x="false" flip_y="false">
        <range left="0.000000" right="1.000000" top="1.000000" bottom="0.000000"/>
        <limitY/>
        <curve name="/gear/right_main/strut/right_main/position" color="#1f77b4"/>
       </plot>
      </DockArea>
      <DockArea name="right_main: valve command (m)">
       <plot style="Lines" mode="TimeSeries" flip_x="false" flip_y="false">
        <range left="0.000000" right="1.000000" top="1.000000" bottom="0.000000"/>
        <limitY/>
        <curve name="/gear/right_main/valve_cmd/right_main/position" color="#1f77b4"/>
       </plot>
      </DockArea>
      <DockArea name="right_main: active force (N)">
       <plot style="Lines" mode="TimeSeries" flip_x="false" flip_y="false">
        <range left="0.000000" right="1.000000" top="1.000000" bottom="0.000000"/>
        <limitY/>
        <curve name="/gear/right_main/strut/right_main/effort" color="#1f77b4"/>
       </plot>
      </DockArea>
     </DockSplitter>
    </DockSplitter>
   </Container>
  </Tab>
  <Tab containers="1" tab_name="runway">
   <Container>
    <DockSplitter orientation="-" sizes="0.500000;0.500000" count="2">
     <DockArea name="runway elevation under each gear (m)">
      <plot style="Lines" mode="TimeSeries" flip_x="false" flip_y="false">
       <range left="0.000000" right="1.000000" top="1.000000" bottom="0.000000"/>
       <limitY/>
       <curve name="/runway/excitation/nose/position" color="#1f77b4"/>
       <curve name="/runway/excitation/left_main/position" color="#d62728"/>
       <curve name="/runway/excitation/right_main/position" color="#2ca02c"/>
      </plot>
     </DockArea>
     <DockArea name="runway elevation rate under each gear (m/s)">
      <plot style="Lines" mode="TimeSeries" flip_x="false" flip_y="false">
       <range left="0.000000" right="1.000000" top="1.000000" bottom="0.000000"/>
       <limitY/>
       <curve name="/runway/excitation/nose/velocity" color="#1f77b4"/>
       <curve name="/runway/excitation/left_main/velocity" color="#d62728"/>
       <curve name="/runway/excitation/right_main/velocity" color="#2ca02c"/>
      </plot>
     </DockArea>
    </DockSplitter>
   </Container>
  </Tab>
  <Tab containers="1" tab_name="timing">
   <Container>
    <DockSplitter orientation="-" sizes="0.333333;0.333333;0.333333" count="3">
     <DockArea name="plant_node: step-period jitter (s)">
      <plot style="Lines" mode="TimeSeries" flip_x="false" flip_y="false">
       <range left="0.000000" right="1.000000" top="1.000000" bottom="0.000000"/>
       <limitY/>
       <curve name="/diagnostics/gear_sim simulated airframe/plant_node: step loop/jitter_p50_s" color="#1f77b4"/>
       <curve name="/diagnostics/gear_sim simulated airframe/plant_node: step loop/jitter_p99_s" color="#d62728"/>
       <curve name="/diagnostics/gear_sim simulated airframe/plant_node: step loop/jitter_max_s" color="#2ca02c"/>
      </plot>
     </DockArea>
     <DockArea name="plant_node: command age (steps)">
      <plot style="Lines" mode="TimeSeries" flip_x="false" flip_y="false">
       <range left="0.000000" right="1.000000" top="1.000000" bottom="0.000000"/>
       <limitY/>
       <curve name="/diagnostics/gear_sim simulated airframe/plant_node: step loop/command_age_p50_steps" color="#1f77b4"/>
       <curve name="/diagnostics/gear_sim simulated airframe/plant_node: step loop/command_age_p99_steps" color="#d62728"/>
       <curve name="/diagnostics/gear_sim simulated airframe/plant_node: step loop/command_age_max_steps" color="#2ca02c"/>
      </plot>
     </DockArea>
     <DockArea name="plant_node: late, missed and overrun steps">
      <plot style="Lines" mode="TimeSeries" flip_x="false" flip_y="false">
       <range left="0.000000" right="1.000000" top="1.000000" bottom="0.000000"/>
       <limitY/>
       <curve name="/diagnostics/gear_sim simulated airframe/plant_node: step loop/late_steps" color="#1f77b4"/>
       <curve name="/diagnostics/gear_sim simulated airframe/plant_node: step loop/missed_steps" color="#d62728"/>
       <curve name="/diagnostics/gear_sim simulated airframe/plant_node: step loop/overrun_steps" color="#2ca02c"/>
      </plot>
     </DockArea>
    </DockSplitter>
   </Container>
  </Tab>
  <currentTabIndex index="0"/>
 </tabbed_widget>
 <use_relative_time_offset enabled="1"/>
 <!-- - - - - - - - - - - - - - - -->
 <!-- - - - - - - - - - - - - - - -->
 <Plugins>
  <plugin ID="DataLoad MCAP"/>
  <plugin ID="ROS2 Topic Subscriber">
   <use_header_stamp value="true"/>
   <discard_large_arrays value="true"/>
   <max_array_size value="100"/>
   <boolean_strings_to_number value="true"/>
   <remove_suffix_from_strings value="true"/>
   <selected_topics value="/airframe/accel;/runway/excitation;/diagnostics;/gear/nose/strut;/gear/nose/valve_cmd;/gear/nose/controller_state;/gear/nose/imu;/gear/left_main/strut;/gear/left_main/valve_cmd;/gear/left_main/controller_state;/gear/left_main/imu;/gear/right_main/strut;/gear/right_main/valve_cmd;/gear/right_main/controller_state;/gear/right_main/imu"/>
  </plugin>
 </Plugins>
 <!-- - - - - - - - - - - - - - - -->
 <previouslyLoaded_Datafiles/>
 <!-- - - - - - - - - - - - - - - -->
 <customMathEquations/>
 <snippets/>
 <!-- - - - - - - - - - - - - - - -->
</root>
