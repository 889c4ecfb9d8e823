<?xml version="1.0" encoding="UTF-8"?>
<fmiModelDescription fmiVersion="3.0" modelName="ExampleGain" instantiationToken="{6e37d005-d965-58d7-9034-25521c0e7167}" description="The template of an FMU over the project&apos;s FMI layer: y = k u" version="0.1.0" generationTool="build-fmu 0.1.0" license="MIT OR Apache-2.0" variableNamingConvention="flat">
  <ModelExchange modelIdentifier="ExampleGain" canGetAndSetFMUState="true" canSerializeFMUState="true" providesDirectionalDerivatives="true" needsCompletedIntegratorStep="false"/>
  <CoSimulation modelIdentifier="ExampleGain" canGetAndSetFMUState="true" canSerializeFMUState="true" providesDirectionalDerivatives="true" canHandleVariableCommunicationStepSize="true" maxOutputDerivativeOrder="0" hasEventMode="false"/>
  <UnitDefinitions>
    <Unit name="s">
      <BaseUnit s="1"/>
    </Unit>
    <Unit name="1">
      <BaseUnit/>
    </Unit>
  </UnitDefinitions>
  <LogCategories>
    <Category name="logStatusWarning" description="Calls that return fmi3Warning"/>
    <Category name="logStatusDiscard" description="Calls that return fmi3Discard (a result outside the model&apos;s domain)"/>
    <Category name="logStatusError" description="Calls that return fmi3Error (illegal call sequence, bad argument or value)"/>
    <Category name="logStatusFatal" description="Calls that return fmi3Fatal (an internal fault)"/>
    <Category name="logAll" description="Every FMI call, with its arguments"/>
  </LogCategories>
  <DefaultExperiment startTime="0" stopTime="1.0" stepSize="0.01" tolerance="1e-6"/>
  <ModelVariables>
    <Float64 name="time" valueReference="1000000" description="Simulation time" causality="independent" variability="continuous" unit="s"/>
    <Float64 name="u" valueReference="0" description="The input" causality="input" variability="continuous" unit="1" start="0.0"/>
    <Float64 name="k" valueReference="1" description="The gain" causality="parameter" variability="fixed" initial="exact" unit="1" start="2.0"/>
    <Float64 name="y" valueReference="2" description="The output, k u" causality="output" variability="continuous" unit="1"/>
  </ModelVariables>
  <ModelStructure>
    <Output valueReference="2" dependencies="0"/>
    <InitialUnknown valueReference="2" dependencies="0 1"/>
  </ModelStructure>
</fmiModelDescription>
