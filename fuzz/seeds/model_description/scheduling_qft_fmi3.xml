<?xml version="1.0" encoding="UTF-8"?>
<fmiModelDescription fmiVersion="3.0" modelName="SchedulingQFT" instantiationToken="{556d071f-6528-fad9-5333-5334e71cbc11}" description="Scheduling QFT controller with integrated fault detection (Jeyasenthil, Lee, Choi 2019): G, Gf and bumpless switching on Eq. (3)" author="fmu-controller" version="0.1.0" generationTool="fmu-export 0.1.0" variableNamingConvention="flat">
  <CoSimulation modelIdentifier="SchedulingQFT" canGetAndSetFMUState="true" canSerializeFMUState="true" canHandleVariableCommunicationStepSize="true"/>
  <UnitDefinitions>
    <Unit name="V"/>
    <Unit name="mm"/>
    <Unit name="s"/>
    <Unit name="rad/s"/>
  </UnitDefinitions>
  <TypeDefinitions>
    <EnumerationType name="Mode">
      <Item name="fault_free" value="1" description="G always: the fault-free QFT design"/>
      <Item name="passive" value="2" description="Gf always: passive fault-tolerant control"/>
      <Item name="scheduling" value="3" description="G until a fault is detected, then Gf: integrated fault detection and control"/>
    </EnumerationType>
    <EnumerationType name="LatchMode">
      <Item name="latch" value="1" description="stay on Gf after the first detection"/>
      <Item name="memoryless" value="2" description="Eq. (3) as written: Gf exactly while the residual exceeds the threshold"/>
      <Item name="hysteresis" value="3" description="back to G after the residual stayed at or below the threshold for dwell_time"/>
    </EnumerationType>
    <EnumerationType name="ThresholdSource">
      <Item name="computed" value="1" description="worst-case fault-free output over the plant set, computed at initialization"/>
      <Item name="tabulated" value="2" description="time,threshold pairs from resources/threshold.csv in place of the computed envelope"/>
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
    <Float64 name="time" valueReference="50" description="Simulation time" causality="independent" variability="continuous"/>
    <Float64 name="u" valueReference="0" description="Control voltage to the piezo actuator (limited to u_max when u_max &gt; 0)" causality="output" variability="continuous" initial="calculated" unit="V"/>
    <Boolean name="fault_detected" valueReference="1" description="Whether a fault is declared, as decided at the start of the last communication step (on the measurement of that step, not one set since)" causality="output" variability="discrete" initial="calculated"/>
    <Int32 name="active_controller" valueReference="2" description="Controller the last communication step ran: 0 = G (fault-free design), 1 = Gf (fault-tolerant design)" causality="output" variability="discrete" initial="calculated" min="0" max="1"/>
    <Float64 name="threshold" valueReference="3" description="Detection threshold max(tolerance, margin * y_max, floor) of the last decision (at the start of the last communication step)" causality="output" variability="continuous" initial="calculated" unit="mm"/>
    <Float64 name="residual" valueReference="4" description="|ym|, low-pass filtered when residual_filter &gt; 0, that the last decision compared with the threshold" causality="output" variability="continuous" initial="calculated" unit="mm"/>
    <Float64 name="detection_time" valueReference="5" description="Communication point of the first detection (the start of the step that first ran on it); -1 until then" causality="output" variability="discrete" initial="calculated" unit="s"/>
    <Float64 name="ym" valueReference="6" description="Measured tip displacement (connect to the plant&apos;s ym)" causality="input" variability="continuous" unit="mm" start="0"/>
    <Float64 name="r" valueReference="7" description="Reference tip displacement; the error is e = r - ym" causality="input" variability="continuous" unit="mm" start="0"/>
    <Enumeration name="mode" valueReference="8" description="Which controller runs: fault_free (G), passive (Gf) or scheduling (G, then Gf on detection)" causality="parameter" variability="fixed" declaredType="Mode" start="3"/>
    <Float64 name="gain_nominal" valueReference="9" description="Gain of G, Eq. (8); jointly limited: the fault-free closed loop must be stable" causality="parameter" variability="fixed" min="1e-9" max="1000000000" start="13.5"/>
    <Float64 name="gain_faulty" valueReference="10" description="Gain of Gf, Eq. (9)" causality="parameter" variability="fixed" min="1e-9" max="1000000000" start="83"/>
    <Float64 name="zero1_w" valueReference="11" description="Natural frequency of the first complex zero pair; jointly limited: the fault-free closed loop must be stable" causality="parameter" variability="fixed" unit="rad/s" min="0.001" max="10000000" start="27.89"/>
    <Float64 name="zero1_zeta" valueReference="12" description="Damping of the first complex zero pair; jointly limited: the fault-free closed loop must be stable" causality="parameter" variability="fixed" min="0" max="1000" start="0.1992"/>
    <Float64 name="zero2_w" valueReference="13" description="Natural frequency of the second complex zero pair; jointly limited: the fault-free closed loop must be stable" causality="parameter" variability="fixed" unit="rad/s" min="0.001" max="10000000" start="233.5"/>
    <Float64 name="zero2_zeta" valueReference="14" description="Damping of the second complex zero pair; jointly limited: the fault-free closed loop must be stable" causality="parameter" variability="fixed" min="0" max="1000" start="0.189"/>
    <Float64 name="pole1_w" valueReference="15" description="Natural frequency of the first complex pole pair; jointly limited: the fault-free closed loop must be stable" causality="parameter" variability="fixed" unit="rad/s" min="0.001" max="10000000" start="188"/>
    <Float64 name="pole1_zeta" valueReference="16" description="Damping of the first complex pole pair; jointly limited: the fault-free closed loop must be stable" causality="parameter" variability="fixed" min="0" max="1000" start="0.3126"/>
    <Float64 name="pole2_w" valueReference="17" description="Natural frequency of the second complex pole pair; jointly limited: the fault-free closed loop must be stable" causality="parameter" variability="fixed" unit="rad/s" min="0.001" max="10000000" start="3490"/>
    <Float64 name="pole2_zeta" valueReference="18" description="Damping of the second complex pole pair; jointly limited: the fault-free closed loop must be stable" causality="parameter" variability="fixed" min="0" max="1000" start="0.6715"/>
    <Boolean name="integrator" valueReference="19" description="Include the factor 1/s in G and Gf (the reading of Eq. (8)/(9) that meets spec (7)); without it the co-simulated loop is unstable at every useful gain, which the envelope&apos;s check refuses; jointly limited: the fault-free closed loop must be stable and the work budget" causality="parameter" variability="fixed" start="true"/>
    <Float64 name="u_max" valueReference="20" description="Actuator voltage limit with anti-windup; 0 = no limit (the paper)" causality="parameter" variability="fixed" unit="V" min="0" start="0"/>
    <Enumeration name="latch_mode" valueReference="21" description="What the detector does after a detection" causality="parameter" variability="fixed" declaredType="LatchMode" start="1"/>
    <Float64 name="dwell_time" valueReference="22" description="Hysteresis: time the residual must stay at or below the threshold before release" causality="parameter" variability="fixed" unit="s" min="0" start="0.5"/>
    <Enumeration name="threshold_source" valueReference="23" description="Where y_max(t) comes from; jointly limited: tabulated needs the importer&apos;s resources folder" causality="parameter" variability="fixed" declaredType="ThresholdSource" start="1"/>
    <Float64 name="bd_pole" valueReference="24" description="Pole a of the disturbance tolerance Bd(s) = s/(s + a), Eq. (7)" causality="parameter" variability="fixed" unit="rad/s" min="0.001" max="10000000" start="2.5"/>
    <Float64 name="disturbance_amplitude" valueReference="25" description="Expected output-disturbance step amplitude" causality="parameter" variability="fixed" unit="mm" start="0.1"/>
    <Float64 name="disturbance_time" valueReference="26" description="Expected output-disturbance step time; jointly limited, with a stop time: the initialization work budget (the envelope covers stop time - disturbance_time)" causality="parameter" variability="fixed" unit="s" start="0.5"/>
    <Float64 name="margin" valueReference="27" description="Safety factor on the worst-case fault-free output y_max" causality="parameter" variability="fixed" min="0" start="1.2"/>
    <Float64 name="threshold_floor" valueReference="28" description="Lowest threshold: guards against noise, round-off and plants between the samples" causality="parameter" variability="fixed" unit="mm" min="0" start="0.0005"/>
    <Float64 name="residual_filter" valueReference="29" description="Time constant of the first-order low-pass applied to ym before |.| is compared (0 = none, Eq. (3) as written)" causality="parameter" variability="fixed" unit="s" min="0" start="0.0005"/>
    <Float64 name="envelope_step" valueReference="30" description="Time grid of the computed y_max envelope (rounded to a multiple of envelope_sampling); jointly limited: the initialization work budget (plants x grid points x steps)" causality="parameter" variability="fixed" unit="s" min="2.2250738585072014e-308" max="100" start="0.001"/>
    <Float64 name="envelope_sampling" valueReference="31" description="Communication step the envelope&apos;s loop is sampled with (0 = continuous loop); a decision after a longer step is refused (the envelope does not bound that loop); jointly limited: the sampled loop must be stable and within the initialization work budget" causality="parameter" variability="fixed" unit="s" min="0" max="1" start="0.0001"/>
    <Float64 name="envelope_window" valueReference="32" description="y_max(t) is the worst case over [t - window, t + window]: covers plants between the samples; jointly limited: at most 1e7 envelope_step (widened by that many grid steps each side)" causality="parameter" variability="fixed" unit="s" min="0" max="100" start="0.1"/>
    <Float64 name="envelope_horizon" valueReference="33" description="Envelope length after the disturbance when the experiment has no stop time; jointly limited: the initialization work budget (plants x grid points x steps)" causality="parameter" variability="fixed" unit="s" min="0" start="10"/>
    <Int32 name="n_random" valueReference="34" description="Seeded random plants added to the 128 vertex plants of the envelope; jointly limited: the initialization work budget (plants x grid points x steps)" causality="parameter" variability="fixed" min="0" max="100000" start="128"/>
    <Int32 name="seed" valueReference="35" description="Seed of the random plants" causality="parameter" variability="fixed" min="0" start="1"/>
    <Float64 name="plant_k_min" valueReference="36" description="Plant set, Eq. (5): lower bound of the gain k; jointly limited: at most plant_k_max, and the closed loop must be stable" causality="parameter" variability="fixed" min="1e-9" max="1000000000" start="0.2"/>
    <Float64 name="plant_k_max" valueReference="37" description="Plant set: upper bound of k; jointly limited: at least plant_k_min, and the closed loop must be stable" causality="parameter" variability="fixed" min="1e-9" max="1000000000" start="0.8"/>
    <Float64 name="plant_w1_min" valueReference="38" description="Plant set: lower bound of the first mode&apos;s frequency w1; jointly limited: at most plant_w1_max, and the closed loop must be stable" causality="parameter" variability="fixed" unit="rad/s" min="0.001" max="10000000" start="30"/>
    <Float64 name="plant_w1_max" valueReference="39" description="Plant set: upper bound of w1; jointly limited: at least plant_w1_min, and the closed loop must be stable" causality="parameter" variability="fixed" unit="rad/s" min="0.001" max="10000000" start="36"/>
    <Float64 name="plant_w2_min" valueReference="40" description="Plant set: lower bound of the second mode&apos;s frequency w2; jointly limited: at most plant_w2_max, and the closed loop must be stable" causality="parameter" variability="fixed" unit="rad/s" min="0.001" max="10000000" start="121.6"/>
    <Float64 name="plant_w2_max" valueReference="41" description="Plant set: upper bound of w2; jointly limited: at least plant_w2_min, and the closed loop must be stable" causality="parameter" variability="fixed" unit="rad/s" min="0.001" max="10000000" start="122.7"/>
    <Float64 name="plant_w3_min" valueReference="42" description="Plant set: lower bound of the zero frequency w3; jointly limited: at most plant_w3_max, and the closed loop must be stable" causality="parameter" variability="fixed" unit="rad/s" min="0.001" max="10000000" start="71.5"/>
    <Float64 name="plant_w3_max" valueReference="43" description="Plant set: upper bound of w3; jointly limited: at least plant_w3_min, and the closed loop must be stable" causality="parameter" variability="fixed" unit="rad/s" min="0.001" max="10000000" start="80"/>
    <Float64 name="plant_zeta1_min" valueReference="44" description="Plant set: lower bound of the first mode&apos;s damping; jointly limited: at most plant_zeta1_max, and the closed loop must be stable" causality="parameter" variability="fixed" min="0" max="1000" start="0.03"/>
    <Float64 name="plant_zeta1_max" valueReference="45" description="Plant set: upper bound of the first mode&apos;s damping; jointly limited: at least plant_zeta1_min, and the closed loop must be stable" causality="parameter" variability="fixed" min="0" max="1000" start="0.044"/>
    <Float64 name="plant_zeta2_min" valueReference="46" description="Plant set: lower bound of the second mode&apos;s damping; jointly limited: at most plant_zeta2_max, and the closed loop must be stable" causality="parameter" variability="fixed" min="0" max="1000" start="0.09"/>
    <Float64 name="plant_zeta2_max" valueReference="47" description="Plant set: upper bound of the second mode&apos;s damping; jointly limited: at least plant_zeta2_min, and the closed loop must be stable" causality="parameter" variability="fixed" min="0" max="1000" start="0.11"/>
    <Float64 name="plant_zeta3_min" valueReference="48" description="Plant set: lower bound of the zero damping; jointly limited: at most plant_zeta3_max, and the closed loop must be stable" causality="parameter" variability="fixed" min="0" max="1000" start="0.05"/>
    <Float64 name="plant_zeta3_max" valueReference="49" description="Plant set: upper bound of the zero damping; jointly limited: at least plant_zeta3_min, and the closed loop must be stable" causality="parameter" variability="fixed" min="0" max="1000" start="0.059"/>
  </ModelVariables>
  <ModelStructure>
    <Output valueReference="0"/>
    <Output valueReference="1" dependencies=""/>
    <Output valueReference="2" dependencies=""/>
    <Output valueReference="3" dependencies=""/>
    <Output valueReference="4" dependencies=""/>
    <Output valueReference="5" dependencies=""/>
    <InitialUnknown valueReference="0"/>
    <InitialUnknown valueReference="1"/>
    <InitialUnknown valueReference="2"/>
    <InitialUnknown valueReference="3"/>
    <InitialUnknown valueReference="4"/>
    <InitialUnknown valueReference="5"/>
  </ModelStructure>
</fmiModelDescription>
