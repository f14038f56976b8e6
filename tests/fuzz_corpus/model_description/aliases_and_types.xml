<?xml version="1.0" encoding="UTF-8"?>
<fmiModelDescription fmiVersion="2.0.4" modelName="aliases" guid="{a11a5e5-0000-0000-0000-000000000001}" generationTool="hand">
  <CoSimulation modelIdentifier="aliases_1" canHandleVariableCommunicationStepSize="true" canGetAndSetFMUstate="true"/>
  <UnitDefinitions>
    <Unit name="m/s"><BaseUnit m="1" s="-1"/><DisplayUnit name="km/h" factor="0.2777777777777778"/></Unit>
  </UnitDefinitions>
  <TypeDefinitions>
    <SimpleType name="Gear"><Enumeration><Item name="neutral" value="0"/><Item name="first" value="1"/></Enumeration></SimpleType>
  </TypeDefinitions>
  <DefaultExperiment startTime="0" stopTime="10" stepSize="0.01" tolerance="1e-6"/>
  <ModelVariables>
    <ScalarVariable name="time" valueReference="0" causality="independent"><Real unit="s"/></ScalarVariable>
    <ScalarVariable name="v" valueReference="1" causality="output" initial="exact"><Real start="0" unit="m/s" displayUnit="km/h" min="-1" max="100"/></ScalarVariable>
    <ScalarVariable name="speed" valueReference="1" causality="local"><Real/></ScalarVariable>
    <ScalarVariable name="u" valueReference="2" causality="input"><Real start="1.5e0"/></ScalarVariable>
    <ScalarVariable name="gear" valueReference="1" causality="input" variability="discrete"><Enumeration declaredType="Gear" start="1"/></ScalarVariable>
    <ScalarVariable name="count" valueReference="2" causality="output" variability="discrete" initial="exact"><Integer start="-3" min="-10" max="10"/></ScalarVariable>
    <ScalarVariable name="on" valueReference="1" causality="parameter" variability="tunable" initial="exact"><Boolean start="true"/></ScalarVariable>
    <ScalarVariable name="label" valueReference="1" causality="parameter" variability="fixed" initial="exact"><String start="a &amp; b"/></ScalarVariable>
  </ModelVariables>
  <ModelStructure><Outputs><Unknown index="2"/><Unknown index="6"/></Outputs></ModelStructure>
</fmiModelDescription>
