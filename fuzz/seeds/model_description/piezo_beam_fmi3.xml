<?xml version="1.0" encoding="UTF-8"?>
<fmiModelDescription fmiVersion="3.0" modelName="PiezoBeam" instantiationToken="{f2c34864-261e-1ac5-53a2-a1b05cf5b890}" description="Piezo-actuated flexible cantilever beam (Eq. 5) with actuator/sensor faults and output disturbance" author="fault-tolerant vibration control project" version="0.1.0" generationTool="fmu-export 0.1.0" variableNamingConvention="flat">
  <CoSimulation modelIdentifier="PiezoBeam" canGetAndSetFMUState="true" canSerializeFMUState="true" canHandleVariableCommunicationStepSize="true"/>
  <UnitDefinitions>
    <Unit name="mm/V"/>
    <Unit name="rad/s"/>
    <Unit name="mm"/>
    <Unit name="s"/>
    <Unit name="V"/>
  </UnitDefinitions>
  <TypeDefinitions>
    <EnumerationType name="FaultMode">
      <Item name="none" value="1" description="No fault: ka = ks = 1"/>
      <Item name="fixed" value="2" description="ka = ka_start, ks = ks_start from fault_start on (paper case i)"/>
      <Item name="ramp" value="3" description="Linear from (ka_start, ks_start) at fault_start to (ka_end, ks_end) at fault_end, then held (paper case ii)"/>
    </EnumerationType>
  </TypeDefinitions>
  <LogCategories>
    <Category name="logEvents" description="Events: initialization, detections, state changes"/>
    <Category name="logStatusWarning" description="Messages of calls returning fmi3Warning"/>
    <Category name="logStatusError" description="Messages of calls returning fmi3Error or fmi3Fatal"/>
    <Category name="logAll" description="Every call"/>
  </LogCategories>
  <DefaultExperiment startTime="0" stopTime="10" tolerance="1e-6" stepSize="0.0001"/>
  <ModelVariables>
    <Float64 name="time" valueReference="27" description="Simulation time" causality="independent" variability="continuous"/>
    <Float64 name="k" valueReference="0" description="Static gain of Eq. (5) (paper: [0.2, 0.8])" causality="parameter" variability="fixed" unit="mm/V" min="1e-9" max="1000000000" start="0.5"/>
    <Float64 name="w1" valueReference="1" description="First mode frequency (paper: [30, 36])" causality="parameter" variability="fixed" unit="rad/s" min="0.001" max="10000000" start="33"/>
    <Float64 name="w2" valueReference="2" description="Second mode frequency (paper: [121.6, 122.7])" causality="parameter" variability="fixed" unit="rad/s" min="0.001" max="10000000" start="122.15"/>
    <Float64 name="w3" valueReference="3" description="Zero pair frequency (paper: [71.5, 80])" causality="parameter" variability="fixed" unit="rad/s" min="0.001" max="10000000" start="75.75"/>
    <Float64 name="z1" valueReference="4" description="First mode damping ratio (paper: [0.03, 0.044])" causality="parameter" variability="fixed" min="0" max="1000" start="0.037"/>
    <Float64 name="z2" valueReference="5" description="Second mode damping ratio (paper: [0.09, 0.11])" causality="parameter" variability="fixed" min="0" max="1000" start="0.1"/>
    <Float64 name="z3" valueReference="6" description="Zero pair damping ratio (paper: [0.05, 0.059])" causality="parameter" variability="fixed" min="0" max="1000" start="0.0545"/>
    <Float64 name="disturbance_amplitude" valueReference="7" description="Built-in output disturbance step added to y" causality="parameter" variability="fixed" unit="mm" start="0.1"/>
    <Float64 name="disturbance_time" valueReference="8" description="Time of the built-in disturbance step" causality="parameter" variability="fixed" unit="s" start="0.5"/>
    <Enumeration name="fault_mode" valueReference="9" description="Built-in fault schedule" causality="parameter" variability="fixed" declaredType="FaultMode" start="2"/>
    <Float64 name="fault_start" valueReference="10" description="Fault onset; jointly limited: before fault_end in ramp mode" causality="parameter" variability="fixed" unit="s" start="5"/>
    <Float64 name="fault_end" valueReference="11" description="End of the ramp (ramp mode); jointly limited: after fault_start in ramp mode" causality="parameter" variability="fixed" unit="s" start="6"/>
    <Float64 name="ka_start" valueReference="12" description="Actuator fault magnitude at onset" causality="parameter" variability="fixed" min="0" start="0.5"/>
    <Float64 name="ka_end" valueReference="13" description="Actuator fault magnitude at the end of the ramp" causality="parameter" variability="fixed" min="0" start="0.5"/>
    <Float64 name="ks_start" valueReference="14" description="Sensor fault magnitude at onset" causality="parameter" variability="fixed" min="0" start="0.5"/>
    <Float64 name="ks_end" valueReference="15" description="Sensor fault magnitude at the end of the ramp" causality="parameter" variability="fixed" min="0" start="0.5"/>
    <Float64 name="noise_sigma" valueReference="16" description="Standard deviation of Gaussian sensor noise on ym" causality="parameter" variability="fixed" unit="mm" min="0" start="0"/>
    <Int32 name="noise_seed" valueReference="17" description="Seed of the sensor noise; the noise at time t depends only on (seed, t)" causality="parameter" variability="fixed" start="0"/>
    <Float64 name="u" valueReference="18" description="Control voltage demanded of the actuator" causality="input" variability="continuous" unit="V" start="0"/>
    <Float64 name="d" valueReference="19" description="Additional output disturbance added to y" causality="input" variability="continuous" unit="mm" start="0"/>
    <Float64 name="ka_ext" valueReference="20" description="Additional multiplicative actuator fault" causality="input" variability="continuous" start="1"/>
    <Float64 name="ks_ext" valueReference="21" description="Additional multiplicative sensor fault" causality="input" variability="continuous" start="1"/>
    <Float64 name="y" valueReference="22" description="True tip displacement (beam + disturbances)" causality="output" variability="continuous" initial="calculated" unit="mm"/>
    <Float64 name="ym" valueReference="23" description="Measured tip displacement: ks * y + noise" causality="output" variability="continuous" initial="calculated" unit="mm"/>
    <Float64 name="ka" valueReference="24" description="Effective actuator fault magnitude" causality="output" variability="continuous" initial="calculated"/>
    <Float64 name="ks" valueReference="25" description="Effective sensor fault magnitude" causality="output" variability="continuous" initial="calculated"/>
    <Float64 name="u_applied" valueReference="26" description="Voltage the actuator delivers: ka * u" causality="output" variability="continuous" initial="calculated" unit="V"/>
  </ModelVariables>
  <ModelStructure>
    <Output valueReference="22"/>
    <Output valueReference="23"/>
    <Output valueReference="24"/>
    <Output valueReference="25"/>
    <Output valueReference="26"/>
    <InitialUnknown valueReference="22"/>
    <InitialUnknown valueReference="23"/>
    <InitialUnknown valueReference="24"/>
    <InitialUnknown valueReference="25"/>
    <InitialUnknown valueReference="26"/>
  </ModelStructure>
</fmiModelDescription>
